"""Control laws shared by every backend of the `Robot` protocol (the simulated cell in `sim/`,
the FR3 in `fr3/`): numpy and the protocol's types only, so neither backend imports the
other to reach them."""
