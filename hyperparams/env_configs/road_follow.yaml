# The road task of the follow-mode study (eadrl compare --config): the lane mode with a[0] added to IDM car following
# (action_mode follow: the zero action follows the traffic in its lane, as LOS path following is the sea's zero
# action; a lane change beyond +-0.5 on a[1], the lane-centring law steers), one decision per 0.2 s.
action_mode: follow
decision_interval_s: 0.2
