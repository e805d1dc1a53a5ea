# sim_hal/: the host simulation standing in for the hardware (filled by the navigator issue).
