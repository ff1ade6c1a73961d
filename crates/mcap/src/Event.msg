std_msgs/Header header
# estop, rcm_lost or insertion_limited.
string event
# start or end.
string phase
