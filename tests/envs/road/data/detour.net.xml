<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-23T20:57:55.640764+00:00 by Eclipse SUMO netconvert 1.29.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="detour.nod.xml"/>
        <edge-files value="detour.edg.xml"/>
    </input>

    <output>
        <output-file value="detour.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <tls_building>
        <tls.default-type value="static"/>
    </tls_building>

    <junctions>
        <no-turnarounds value="true"/>
        <junctions.corner-detail value="5"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1400.00,150.00" origBoundary="0.00,0.00,1400.00,150.00" projParameter="!"/>

    <edge id=":e_0" function="internal">
        <lane id=":e_0_0" index="0" allow="bus" speed="30.00" length="18.69" shape="984.19,-1.60 987.71,-2.60 991.26,-4.80 995.61,-7.00 1001.50,-8.00"/>
    </edge>
    <edge id=":e_1" function="internal">
        <lane id=":e_1_0" index="0" speed="22.36" length="17.46" shape="985.06,2.10 989.74,-0.66 992.93,-2.84 996.29,-4.28 1001.50,-4.80"/>
        <lane id=":e_1_1" index="1" speed="21.45" length="17.46" shape="986.49,4.96 990.78,2.39 993.67,0.31 996.73,-1.09 1001.50,-1.60"/>
    </edge>
    <edge id=":m_0" function="internal">
        <lane id=":m_0_0" index="0" allow="bus" speed="30.00" length="18.69" shape="398.50,-8.00 404.39,-7.00 408.74,-4.80 412.29,-2.60 415.81,-1.60"/>
    </edge>
    <edge id=":m_1" function="internal">
        <lane id=":m_1_0" index="0" speed="22.36" length="18.19" shape="398.50,-4.80 403.71,-4.28 407.07,-2.84 410.26,-0.66 414.94,2.10"/>
        <lane id=":m_1_1" index="1" speed="21.45" length="16.72" shape="398.50,-1.60 403.27,-1.09 406.33,0.31 409.22,2.39 413.51,4.96"/>
    </edge>
    <edge id=":n_0" function="internal">
        <lane id=":n_0_0" index="0" speed="4.08" length="1.49" shape="699.28,144.28 699.64,144.41 700.00,144.45 700.36,144.41 700.72,144.28"/>
        <lane id=":n_0_1" index="1" speed="6.42" length="4.46" shape="697.85,147.14 698.93,147.54 700.00,147.67 701.07,147.54 702.15,147.14"/>
    </edge>

    <edge id="bus_link" from="m" to="e" priority="-1">
        <lane id="bus_link_0" index="0" allow="bus" speed="30.00" length="568.38" shape="415.81,-1.60 984.19,-1.60"/>
    </edge>
    <edge id="down" from="n" to="e" priority="-1">
        <lane id="down_0" index="0" speed="30.00" length="317.91" shape="700.72,144.28 985.06,2.10"/>
        <lane id="down_1" index="1" speed="30.00" length="317.91" shape="702.15,147.14 986.49,4.96"/>
    </edge>
    <edge id="exit" from="e" to="x" priority="-1">
        <lane id="exit_0" index="0" speed="30.00" length="398.50" shape="1001.50,-8.00 1400.00,-8.00"/>
        <lane id="exit_1" index="1" speed="30.00" length="398.50" shape="1001.50,-4.80 1400.00,-4.80"/>
        <lane id="exit_2" index="2" speed="30.00" length="398.50" shape="1001.50,-1.60 1400.00,-1.60"/>
    </edge>
    <edge id="up" from="m" to="n" priority="-1">
        <lane id="up_0" index="0" speed="30.00" length="317.91" shape="414.94,2.10 699.28,144.28"/>
        <lane id="up_1" index="1" speed="30.00" length="317.91" shape="413.51,4.96 697.85,147.14"/>
    </edge>
    <edge id="west" from="w" to="m" priority="-1">
        <lane id="west_0" index="0" speed="30.00" length="398.50" shape="0.00,-8.00 398.50,-8.00"/>
        <lane id="west_1" index="1" speed="30.00" length="398.50" shape="0.00,-4.80 398.50,-4.80"/>
        <lane id="west_2" index="2" speed="30.00" length="398.50" shape="0.00,-1.60 398.50,-1.60"/>
    </edge>

    <junction id="e" type="priority" x="1000.00" y="0.00" incLanes="bus_link_0 down_0 down_1" intLanes=":e_0_0 :e_1_0 :e_1_1" shape="1001.50,0.00 1001.50,-9.60 997.65,-9.13 994.96,-7.94 990.73,-4.86 988.03,-3.67 984.19,-3.20 984.19,0.00 984.35,0.67 987.21,6.40 990.16,4.71 992.29,3.18 994.04,1.88 995.87,0.88 998.21,0.23">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="m" type="priority" x="400.00" y="0.00" incLanes="west_0 west_1 west_2" intLanes=":m_0_0 :m_1_0 :m_1_1" shape="412.79,6.40 415.65,0.67 415.81,0.00 415.81,-3.20 411.97,-3.67 409.27,-4.86 405.04,-7.94 402.35,-9.13 398.50,-9.60 398.50,0.00 401.79,0.23 404.13,0.88 405.96,1.88 407.71,3.18 409.84,4.71">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="n" type="priority" x="700.00" y="150.00" incLanes="up_0 up_1" intLanes=":n_0_0 :n_0_1" shape="702.86,148.57 700.00,142.84 697.14,148.57 699.05,149.20 700.00,149.28 700.95,149.20 701.91,148.97">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="w" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-9.60"/>
    <junction id="x" type="dead_end" x="1400.00" y="0.00" incLanes="exit_0 exit_1 exit_2" intLanes="" shape="1400.00,-9.60 1400.00,0.00"/>

    <connection from="bus_link" to="exit" fromLane="0" toLane="0" via=":e_0_0" dir="s" state="M"/>
    <connection from="down" to="exit" fromLane="0" toLane="1" via=":e_1_0" dir="s" state="M"/>
    <connection from="down" to="exit" fromLane="1" toLane="2" via=":e_1_1" dir="s" state="M"/>
    <connection from="up" to="down" fromLane="0" toLane="0" via=":n_0_0" dir="r" state="M"/>
    <connection from="up" to="down" fromLane="1" toLane="1" via=":n_0_1" dir="r" state="M"/>
    <connection from="west" to="bus_link" fromLane="0" toLane="0" via=":m_0_0" dir="s" state="M"/>
    <connection from="west" to="up" fromLane="1" toLane="0" via=":m_1_0" dir="L" state="M"/>
    <connection from="west" to="up" fromLane="2" toLane="1" via=":m_1_1" dir="L" state="M"/>

    <connection from=":e_0" to="exit" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":e_1" to="exit" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":e_1" to="exit" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":m_0" to="bus_link" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":m_1" to="up" fromLane="0" toLane="0" dir="L" state="M"/>
    <connection from=":m_1" to="up" fromLane="1" toLane="1" dir="L" state="M"/>
    <connection from=":n_0" to="down" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n_0" to="down" fromLane="1" toLane="1" dir="r" state="M"/>

</net>
