<?xml version="1.0" encoding="UTF-8"?>
<!-- A trip between junctions (SUMO needs its option junction-taz to run it). -->
<routes>
    <trip id="t_junctions" depart="0" fromJunction="w" toJunction="x"/>
</routes>
