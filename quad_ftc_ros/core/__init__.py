"""Pure numpy/scipy implementation of the paper's model, controller, faults and delays."""
