std_msgs/Header header
# estop, rcm_lost, insertion_limited or watchdog (tele-op: no valid datagram in time).
string event
# start or end.
string phase
