"""Models trained offline and run live: gesture templates, the joint correction network."""
