# The tangential state of one agent, sent to its neighbours at every sampling instant.

# Time of the sampling instant k: t = k / rate (simulated time under a lockstep clock,
# the launch's wall clock otherwise).
builtin_interfaces/Time stamp

# Name of the sending agent (the NAME in /syncpath/NAME/tangential).
string sender

# Index k of the sampling instant; strictly increasing, also across a restart of the node.
uint32 seq

# Arc-length position along the sender's own curve, in [0, length) (m).
float64 eta

# Rate of eta (m/s).
float64 eta_dot

# The sender's tangential input: the commanded second derivative of eta (m/s^2).
float64 v

# Length of the sender's curve (m).
float64 length

# HMAC-SHA256 of every other field with the launch's key, first 16 bytes
# (canonical layout in the syncpath documentation, docs/middleware.md).
uint8[16] tag
