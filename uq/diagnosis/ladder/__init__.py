"""The ladders: forward selection with a backward check, for the support (and rig) and for the drivetrain."""
