# Snakemake 9 profile for Slurm (plugin: snakemake-executor-plugin-slurm).
# Use: snakemake -s workflows/sweep/Snakefile --workflow-profile workflows/profiles/slurm
# Fill in your cluster's account and partition (or drop them to use sbatch's defaults).
executor: slurm
jobs: 100                       # at most this many jobs queued or running at once
latency-wait: 60                # s to wait for output files on a shared file system
retries: 1                      # resubmit a failed job once
rerun-incomplete: true
printshellcmds: true

default-resources:
  slurm_account: "CHANGE-ME"    # sbatch --account
  slurm_partition: "CHANGE-ME"  # sbatch --partition
  runtime: 60                   # minutes (sbatch --time)
  mem_mb: 1000                  # sbatch --mem
  cpus_per_task: 1              # sbatch --cpus-per-task (the rule's threads raise it)

# Per-rule changes, e.g. more threads and time for each shard of a time-domain sweep:
# set-threads:
#   shard: 8
# set-resources:
#   shard:
#     runtime: 240
#     mem_mb: 8000

# The executor's own settings (snakemake --help lists them under "slurm"):
slurm-logdir: "logs/slurm"      # where sbatch's job logs go
slurm-keep-successful-logs: false
slurm-requeue: false
