"""The measurements the diagnosis reads: support K and C (:mod:`.support`), drivetrain modal frequencies
(:mod:`.modal`)."""
