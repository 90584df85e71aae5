# SAC's own settings per env, on top of common.yml: none (its defaults).
Pendulum-v1: {}
eadrl/SeaEncounter-v0: {}
eadrl/SeaImazu-v0: {}
eadrl/RoadHighway-v0: {}
eadrl/RoadBends-v0: {}
eadrl/RoadAdverse-v0: {}
sea-parallel: {}
