<?xml version="1.0" encoding="UTF-8"?>
<!-- Trips and flows given by their ends only, as randomTrips.py writes them, late in the day (from 25205 s). -->
<routes>
    <trip id="t_edges" depart="25205.00" from="west" to="exit"/>
    <trip id="t_via" depart="25206.00" from="west" to="exit" via="up"/>
    <flow id="f_edges" begin="25210" end="26000" period="5" from="west" to="down"/>
</routes>
