# The road task of the training studies (eadrl compare --config): acceleration and lane changes (action_mode
# lane: a[0] acceleration, a lane change beyond +-0.5 on a[1], the lane-centring law steers), one decision per 0.2 s.
action_mode: lane
decision_interval_s: 0.2
