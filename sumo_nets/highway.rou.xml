<?xml version="1.0" encoding="UTF-8"?>
<!-- Traffic of the straight highway: Poisson arrivals (mean headway 1/0.6 s, about 2,200 vehicles/h) of the
     car/truck mix, about 50 vehicles on the road in steady state. Route "main" is also the ego route. -->
<routes>
    <route id="main" edges="entry main"/>
    <flow id="traffic" type="eadrl_mix" route="main" begin="0" end="1000000" period="exp(0.6)" departLane="random" departSpeed="desired"/>
</routes>
