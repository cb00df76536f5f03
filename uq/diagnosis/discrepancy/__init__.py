"""Where the missing physics sits: the hook-level discrepancy of the support (and rig) and of the drivetrain."""
