# A sharded armlock sweep (workflows/sweep/README.md). Every key can be overridden on the
# command line: snakemake --config shards=8 out=results/big
armlock: armlock          # the armlock binary (a path, or a name on PATH)
design: grace-fo          # a preset name or a design file
set: []                   # --set overrides before the sweep, e.g. ["stages.G4.poles_hz=[0.002,0.002]"]
vary:                     # the axes (cartesian product, first varies slowest)
  - "stages.G0.k=1:8:8:log"
  - "stages.G1.poles_hz[0]=0.3:1.2:6"
band: "1:10"              # band of the minimum suppression (Hz)
doppler: true             # Doppler pulling on the shipped day
extra: []                 # more sweep arguments, e.g. ["--time-domain", "econ", "--duration", "300", "--seeds", "1..3"]
shards: 4                 # number of armlock jobs
threads_per_shard: 1      # rayon threads per job (RAYON_NUM_THREADS)
out: results/sweep        # shard-I/ folders and merged/
figures: true             # draw the trade figures after the merge
