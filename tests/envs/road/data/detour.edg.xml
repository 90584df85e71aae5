<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="west" from="w" to="m" numLanes="3" speed="30"/>
    <edge id="bus_link" from="m" to="e" numLanes="1" speed="30" allow="bus"/>
    <edge id="up" from="m" to="n" numLanes="2" speed="30"/>
    <edge id="down" from="n" to="e" numLanes="2" speed="30"/>
    <edge id="exit" from="e" to="x" numLanes="3" speed="30"/>
</edges>
