<?xml version="1.0" encoding="UTF-8"?>
<!-- Test network of the own-network tests: a short bus-only link (m -> e) and a longer detour for cars (m -> n -> e).
     Built by netconvert with the options of every bundled net (tests/envs/road/test_networks.py rebuilds it). -->
<nodes>
    <node id="w" x="0" y="0" type="priority"/>
    <node id="m" x="400" y="0" type="priority"/>
    <node id="n" x="700" y="150" type="priority"/>
    <node id="e" x="1000" y="0" type="priority"/>
    <node id="x" x="1400" y="0" type="priority"/>
</nodes>
