<?xml version="1.0" encoding="UTF-8"?>
<!-- Every way a route file names a whole route: a <route>, vehicles referencing it or embedding their own, a flow on it. -->
<routes>
    <vType id="car" vClass="passenger"/>
    <route id="detour" edges="west up down exit"/>
    <vehicle id="veh_ref" type="car" route="detour" depart="5"/>
    <vehicle id="veh_embedded" type="car" depart="3">
        <route edges="west up down exit"/>
    </vehicle>
    <flow id="flow_on_route" type="car" route="detour" begin="10" end="600" period="4"/>
</routes>
