# EADRL's own settings per env (on top of common.yml): none. Its stage 1 (function learning) ends at the latest
# after a quarter of the budget (function_learning_share, the default) and at the earliest after 2,000 steps.
Pendulum-v1: {}
eadrl/SeaEncounter-v0: {}
eadrl/SeaImazu-v0: {}
eadrl/RoadHighway-v0: {}
eadrl/RoadBends-v0: {}
eadrl/RoadAdverse-v0: {}
sea-parallel: {}
