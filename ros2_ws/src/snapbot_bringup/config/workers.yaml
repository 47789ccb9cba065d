# Over any sim graph with rollout workers (scripts/start_graph.sh sim
# --workers N, N <= 8): each sim in its namespace /wK draws its reset noise
# and its friction and mass scales from seed + K - 1.
/w1/sim:
  ros__parameters:
    seed_offset: 0
/w2/sim:
  ros__parameters:
    seed_offset: 1
/w3/sim:
  ros__parameters:
    seed_offset: 2
/w4/sim:
  ros__parameters:
    seed_offset: 3
/w5/sim:
  ros__parameters:
    seed_offset: 4
/w6/sim:
  ros__parameters:
    seed_offset: 5
/w7/sim:
  ros__parameters:
    seed_offset: 6
/w8/sim:
  ros__parameters:
    seed_offset: 7
