<?xml version="1.0" encoding="UTF-8"?>
<!-- Vehicle types shared by every network (ids prefixed "eadrl_" so that they cannot clash with a user's own types). Car and truck follow SUMO's vehicle-type defaults
     (sumo.dlr.de/docs/Vehicle_Type_Parameter_Defaults.html: passenger accel 2.6, decel 4.5, emergencyDecel 9,
     sigma 0.5; truck accel 1.3, decel 4.0, emergencyDecel 7) with a 4.5 m car and a 12 m rigid truck.
     The ego type has sigma 0, accel 3, decel 6 and emergencyDecel 9 m/s^2 (its motion comes from the bicycle
     model; these values only matter while SUMO inserts it). -->
<additional>
    <vType id="eadrl_car" vClass="passenger" length="4.5" width="1.8" minGap="2.5" accel="2.6" decel="4.5"
           emergencyDecel="9.0" sigma="0.5" speedFactor="normc(1.0,0.1,0.7,1.3)" color="0.75,0.75,0.75"/>
    <vType id="eadrl_truck" vClass="truck" length="12.0" width="2.5" minGap="2.5" accel="1.3" decel="4.0"
           emergencyDecel="7.0" sigma="0.5" maxSpeed="25.0" speedFactor="normc(1.0,0.05,0.8,1.1)" color="0.35,0.45,0.85"/>
    <vTypeDistribution id="eadrl_mix" vTypes="eadrl_car eadrl_truck" probabilities="0.9 0.1"/>
    <vType id="eadrl_ego" vClass="passenger" length="4.5" width="1.8" minGap="2.5" accel="3.0" decel="6.0" speedFactor="1"
           emergencyDecel="9.0" sigma="0.0" maxSpeed="40.0" color="0.9,0.1,0.1"/>
</additional>
