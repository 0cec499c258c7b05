# Lockstep handshake: a node answers each simulation step once it has processed it.

string node                        # answering node's name
uint64 step                        # simulation step number being acknowledged
builtin_interfaces/Time stamp      # sim time of that step
