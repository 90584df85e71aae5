# EADRL's own settings per env (on top of common.yml): none. Its stage 1 (function learning) ends at the latest
# after a quarter of the budget (function_learning_share, the default) and at the earliest after 2,000 steps; its
# actor then moves to TD3's update over as many steps as stage 1 lasted (actor_release_steps, the default).
Pendulum-v1: {}
# deployed_actor_tau stays 0 (EADRL acts with its actor, as TD3 does) on every env here. On the sea 0.0001 (an
# average of the actor's weights over 10,000 gradient steps) is what meets the stability goal of issue 11 and 0 is
# what the study's `EADRL` rows were trained with (RESULTS.md "Training stability"); the bundled model is trained
# with 0.0001 and CAPS's terms at 0.1 each, on its command line (models/README.md). The one setting that
# meets that goal on the sea and on the road adds the deployment gate judged on validation episodes
# (`deployment_gate_episodes=10 deployment_gate_validation=true`, off here): it does so by deploying stage 1's
# policy most of the time, which drives as the classical controller of the zero action does (RESULTS.md, "The
# deployment gate"), so it is not a default.
# CAPS's smoothness terms (temporal_smoothness, spatial_smoothness) stay 0: at 0.1 each they end the bang-bang
# heading action but raise EADRL's dispersion across time on the sea to 1.48x TD3's (RESULTS.md, "CAPS's
# smoothness terms").
# On the sea and the road the classic states are the declared cells refined by leaders (the "auto" partition) with
# up to 2,048 of them: `python benchmarks/classic_states.py --world sea --episodes 100` (LOS, 15,251 observations)
# opens 515-591 at radius 0.1, and the declared cells alone leave a median quantisation error of 0.37 (sea) and put
# 91 % of keep-lane's road observations in one cell (`--world road --episodes 10`), against 0.05 refined.
navigation: &navigation
  max_classic_states: 2048
eadrl/SeaEncounter-v0: *navigation
eadrl/SeaImazu-v0: *navigation
eadrl/RoadHighway-v0: *navigation
eadrl/RoadBends-v0: *navigation
eadrl/RoadAdverse-v0: *navigation
sea-parallel: *navigation
