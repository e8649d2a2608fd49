"""The paper's failure detector: clusters -> elements -> descriptors -> decision, and the experiments."""
