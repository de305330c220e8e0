# Compact rows of a sweep folder from its cases' summary.json (the figures by the measured stream).
import json, sys, os, glob
def roshko(re):
    if 50 <= re <= 150: return 0.212 - 4.5 / re
    if 300 <= re <= 2000: return 0.212 - 2.7 / re
    return None
print("| Re | St (U_s) | Cd (U_s) = pressure + friction | Cl rms (U_s) | noise ratio | exit non-uniformity | corrected St / Cd / Cl rms | momentum imbalance | stopped | case wall s |")
print("|---|---|---|---|---|---|---|---|---|---|")
dirs = sorted(glob.glob(os.path.join(sys.argv[1], 're*')), key=lambda d: float(d.rsplit('re', 1)[1]))
for d in dirs:
    f = os.path.join(d, 'summary.json')
    if not os.path.exists(f): continue
    s = json.load(open(f)); m = s['metrics']
    if s['status'] != 'ok': continue
    sn = m['stream_normalised']; bc = m['blockage_corrected']
    stop = f"{s['stop_reason'].replace('_', ' ')} at {s['simulated_time']:.1f} s"
    print(f"| {m['reynolds']:g} | {sn['strouhal']:.4f} | {sn['cd_mean']:.3f} = {sn['cd_pressure']:.3f} + {sn['cd_viscous']:.3f} | {sn['cl_rms']:.3f} | {m['lift_noise_ratio']:.1f} | {100*m['exit_nonuniformity']:.1f} % | {bc['strouhal']:.3f} / {bc['cd_mean']:.3f} / {bc['cl_rms']:.3f} | {100*m['momentum_imbalance']/m['cd_mean']:+.1f} % | {stop} | {s['wall_seconds']:.0f} |")
