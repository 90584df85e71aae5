<?xml version="1.0" encoding="UTF-8"?>
<!-- Traffic of both intersection networks (Poisson arrivals per route, rates in vehicles/s). Ego routes:
     "straight", "left", "right" (all from the west arm). -->
<routes>
    <route id="straight" edges="WC CE"/>
    <route id="left" edges="WC CN"/>
    <route id="right" edges="WC CS"/>
    <route id="east_west" edges="EC CW"/>
    <route id="east_left" edges="EC CS"/>
    <route id="east_right" edges="EC CN"/>
    <route id="south_north" edges="SC CN"/>
    <route id="south_east" edges="SC CE"/>
    <route id="north_south" edges="NC CS"/>
    <route id="north_west" edges="NC CW"/>
    <flow id="we" type="eadrl_mix" route="straight" begin="0" end="1000000" period="exp(0.14)" departLane="random" departSpeed="desired"/>
    <flow id="wn" type="eadrl_mix" route="left" begin="0" end="1000000" period="exp(0.02)" departLane="best" departSpeed="desired"/>
    <flow id="ws" type="eadrl_mix" route="right" begin="0" end="1000000" period="exp(0.02)" departLane="best" departSpeed="desired"/>
    <flow id="ew" type="eadrl_mix" route="east_west" begin="0" end="1000000" period="exp(0.14)" departLane="random" departSpeed="desired"/>
    <flow id="es" type="eadrl_mix" route="east_left" begin="0" end="1000000" period="exp(0.02)" departLane="best" departSpeed="desired"/>
    <flow id="en" type="eadrl_mix" route="east_right" begin="0" end="1000000" period="exp(0.02)" departLane="best" departSpeed="desired"/>
    <flow id="sn" type="eadrl_mix" route="south_north" begin="0" end="1000000" period="exp(0.04)" departLane="best" departSpeed="desired"/>
    <flow id="se" type="eadrl_mix" route="south_east" begin="0" end="1000000" period="exp(0.01)" departLane="best" departSpeed="desired"/>
    <flow id="ns" type="eadrl_mix" route="north_south" begin="0" end="1000000" period="exp(0.04)" departLane="best" departSpeed="desired"/>
    <flow id="nw" type="eadrl_mix" route="north_west" begin="0" end="1000000" period="exp(0.01)" departLane="best" departSpeed="desired"/>
</routes>
