"""Binding overhead: econ 10 ks (seed 3) from Python vs the CLI; wall and CPU seconds, medians of 5.

Run: `python3 python/bench/overhead.py target/release/armlock`.
"""
import resource, statistics, subprocess, sys, tempfile, time
import armlock
exe = sys.argv[1]
res = {"py-memory": [], "py-out": [], "cli": []}
def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime
for i in range(5):
    for k in res:
        w0, c0, k0 = time.perf_counter(), time.process_time(), child_cpu()
        if k == "py-memory":
            armlock.simulate("grace-fo", model="econ", duration=10000.0, seed=3)
        elif k == "py-out":
            armlock.simulate("grace-fo", model="econ", duration=10000.0, seed=3, out=tempfile.mkdtemp())
        else:
            subprocess.run([exe, "simulate", "--model", "econ", "--duration", "10000", "--seed", "3",
                            "--out", tempfile.mkdtemp()], check=True, capture_output=True)
        res[k].append((time.perf_counter() - w0, time.process_time() - c0 + child_cpu() - k0))
for k, v in res.items():
    w = statistics.median(x[0] for x in v); c = statistics.median(x[1] for x in v)
    print(f"{k:10} wall {[round(x[0], 2) for x in v]} median {w:.3f} s; cpu median {c:.3f} s")
cw = statistics.median(x[1] for x in res["cli"])
for k in ("py-memory", "py-out"):
    print(f"{k} / cli (cpu): {statistics.median(x[1] for x in res[k]) / cw:.4f}")
