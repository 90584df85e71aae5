<?xml version="1.0" encoding="UTF-8"?>
<!-- Traffic of the test road (Poisson arrivals per route, rates in vehicles/s): the main stream along the
     whole road, the opposite urban stream, and cross and turning streams at j1 and j2. Ego route: "main". -->
<routes>
    <route id="main" edges="start s_bend link curve approach between finish"/>
    <route id="urban_south" edges="finish_back between_back approach_back"/>
    <route id="j1_west_east" edges="j1_west_in j1_east_out"/>
    <route id="j1_east_west" edges="j1_east_in j1_west_out"/>
    <route id="j1_west_north" edges="j1_west_in between finish"/>
    <route id="j2_west_east" edges="j2_west_in j2_east_out"/>
    <route id="j2_east_west" edges="j2_east_in j2_west_out"/>
    <route id="j2_east_south" edges="j2_east_in between_back approach_back"/>
    <flow id="main" type="eadrl_mix" route="main" begin="0" end="1000000" period="exp(0.25)" departLane="random" departSpeed="desired"/>
    <flow id="urban_south" type="eadrl_mix" route="urban_south" begin="0" end="1000000" period="exp(0.12)" departLane="random" departSpeed="desired"/>
    <flow id="j1_we" type="eadrl_mix" route="j1_west_east" begin="0" end="1000000" period="exp(0.04)" departLane="best" departSpeed="desired"/>
    <flow id="j1_ew" type="eadrl_mix" route="j1_east_west" begin="0" end="1000000" period="exp(0.04)" departLane="best" departSpeed="desired"/>
    <flow id="j1_wn" type="eadrl_mix" route="j1_west_north" begin="0" end="1000000" period="exp(0.02)" departLane="best" departSpeed="desired"/>
    <flow id="j2_we" type="eadrl_mix" route="j2_west_east" begin="0" end="1000000" period="exp(0.03)" departLane="best" departSpeed="desired"/>
    <flow id="j2_ew" type="eadrl_mix" route="j2_east_west" begin="0" end="1000000" period="exp(0.03)" departLane="best" departSpeed="desired"/>
    <flow id="j2_es" type="eadrl_mix" route="j2_east_south" begin="0" end="1000000" period="exp(0.02)" departLane="best" departSpeed="desired"/>
</routes>
