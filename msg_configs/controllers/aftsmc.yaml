# aftsmc: active FT-SMC. The ftsmc gains (msg_configs/controllers/ftsmc.yaml) apply first; these
# are the keys of its own. It is given the fault state Delta(t - detection_delay) and allocates
# the thrust with that estimate (docs/ARCHITECTURE.md, Control laws).
detection_delay: 0.005    # [s] >= one control period: the fault is known one step late
min_effectiveness: 0.1    # k_hat floor: a lost rotor is not inverted
