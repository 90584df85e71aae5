<?xml version="1.0" encoding="UTF-8"?>
<!-- Traffic of the bends highway: Poisson arrivals, about 1,450 vehicles/h of the car/truck mix. -->
<routes>
    <route id="main" edges="approach s_bend link curve exit"/>
    <flow id="traffic" type="eadrl_mix" route="main" begin="0" end="1000000" period="exp(0.4)" departLane="random" departSpeed="desired"/>
</routes>
