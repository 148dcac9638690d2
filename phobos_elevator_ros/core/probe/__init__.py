"""The released probe: its flight in the Mars-Phobos frame and the Mars atmosphere."""
