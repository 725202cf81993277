"""The HIL bench: plant, ECU and driver peers over python-can, their runners, and whole bench runs."""
