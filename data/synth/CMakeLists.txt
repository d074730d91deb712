# data/synth: library target added with its first sources.
