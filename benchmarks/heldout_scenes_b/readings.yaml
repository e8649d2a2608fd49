# The Figure 1 reading of every scene file of this folder (by file stem), written with the scenes,
# before any was generated or predicted.
small-roundabout: failure
curved-tunnel: failure
noise-barriers: failure
parked-street: favorable
t-junction: favorable
curved-guardrail: failure
bollards-both-sides: failure
irregular-trees: favorable
industrial-yard: favorable
open-road-traffic: failure
