# D2RL-style's own settings per env, on top of common.yml. A state is critical when its observation says so
# (D2RLStyle's docstring). The thresholds mark about 10 % of the default controller's steps (the centre of the
# action box) as critical on training seeds; measured with (about 70 s):
#   python benchmarks/calibrate_d2rl_threshold.py --sea-seeds 50 --road-seeds 20 --target-share 0.10
# Pendulum-v1 declares no observation features, so it is not listed.
#
# Sea: the class defaults, target0_collision_risk >= 0.92 (the riskiest target's CR, = trace max_collision_risk).
# LOS on eadrl/SeaEncounter-v0, seeds 0-49, 7927 steps, share critical by threshold:
#   0.2: 87.3 %, 0.5: 58.7 %, 0.8: 23.8 %, 0.85: 17.5 %, 0.9: 11.7 %, 0.92: 9.6 %, 0.95: 6.7 %, 0.99: 4.2 %
# (10 % at 0.916). SeaImazu and sea-parallel run the same task: the same criticality, calibrated on SeaEncounter.
eadrl/SeaEncounter-v0: {}
eadrl/SeaImazu-v0: {}
sea-parallel: {}
# Road: the least TTC of the lead car and of the crossing, oncoming and following conflicts <= 6.5 s. The env
# reports no scalar criticality; these are its observation's TTC features (capped at ttc_cap_s = 10 s), the ones
# of its safety_margin reward term plus the following conflicts. Keep-lane (the default controller in
# action_mode lane) on eadrl/RoadAdverse-v0 with action_mode lane, decision_interval_s 0.2, seeds 0-19, 6758
# steps, share critical by threshold [s]:
#   1: 1.5 %, 2: 2.9 %, 3: 4.5 %, 4: 6.3 %, 5: 8.0 %, 6: 9.4 %, 6.5: 9.9 %, 7: 10.6 %, 8: 11.8 %, 9.99: 14.0 %
# (10 % at 6.58 s); SUMO's own driver, 18062 steps: 3: 3.2 %, 6.5: 8.8 %, 8: 10.1 %, 9.99: 11.7 %.
# RoadHighway and RoadBends have the same observation and take the same criticality (the default controller keeps
# the lane only in action_mode lane). action_mode follow (hyperparams/env_configs/road_follow.yaml) takes the same
# threshold, not recalibrated for its default controller: follow-lane, 19483 steps: 3: 3.3 %, 6.5: 8.9 %, 7: 10.0 %,
# 9.99: 15.0 % (10 % at 7.0 s).
eadrl/RoadAdverse-v0: &road
  criticality_features: [lead_ttc_s, crossing_conflict_ttc_s, oncoming_conflict_ttc_s, follow_conflict_ttc_s]
  critical_when: below
  criticality_threshold: 6.5
eadrl/RoadHighway-v0: *road
eadrl/RoadBends-v0: *road
