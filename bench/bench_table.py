"""Summary of benchmark records per overlap band, identical to cmhanet_bench's
(src/tools/bench_table.cpp), so tables from both sides can be set side by side.
A peer that reports no correspondences (Open3D) shows IR and FMR as '-'."""
import statistics

BANDS = [
    ("all", lambda o: True),
    (">=0.6", lambda o: o >= 0.6),
    ("0.3-0.6", lambda o: 0.3 <= o < 0.6),
    ("<0.3", lambda o: o < 0.3),
]


def summarise(records):
    bands = {}
    for name, in_band in BANDS:
        rows = [r for r in records if in_band(r["overlap"])]
        n = len(rows)
        if n == 0:
            bands[name] = {"n": 0, "rr": 0.0, "tight_rr": 0.0, "median_rre_deg": 0.0, "median_rte_m": 0.0,
                           "median_time_s": 0.0, "claim_agreement": 0.0, "claimed": 0, "claim_precision": 1.0,
                           "fallbacks": 0, "inlier_ratio": 0.0, "fmr": 0.0}
            continue
        claimed = [r for r in rows if r.get("claimed_success", r["success"])]
        bands[name] = {
            "n": n,
            "rr": sum(r["success"] for r in rows) / n,
            "tight_rr": sum(r.get("tight", False) for r in rows) / n,
            "median_rre_deg": statistics.median(r["rre_deg"] for r in rows),
            "median_rte_m": statistics.median(r["rte_m"] for r in rows),
            "median_time_s": statistics.median(r["time_s"] for r in rows),
            "claim_agreement": sum(r.get("claimed_success", r["success"]) == r["success"] for r in rows) / n,
            "claimed": len(claimed),
            "claim_precision": sum(r["success"] for r in claimed) / len(claimed) if claimed else 1.0,
            "fallbacks": sum(str(r.get("front_end")).startswith("classical (") for r in rows),
        }
        if all("true_inlier_ratio" in r for r in rows):
            bands[name]["inlier_ratio"] = sum(r["true_inlier_ratio"] for r in rows) / n
            bands[name]["fmr"] = sum(r["true_inlier_ratio"] > 0.05 for r in rows) / n
    return bands


def percent(value, width):
    return f"{'-':>{width}} " if value is None else f"{100 * value:>{width}.1f}%"


def format_table(method, bands):
    lines = [f"method: {method}",
             f"{'overlap':<9}{'n':>5}{'RR':>8}{'tight RR':>10}{'med RRE(deg)':>14}{'med RTE(m)':>12}"
             f"{'med t(ms)':>12}{'claim ok':>12}{'claim prec':>12}{'IR':>7}{'FMR':>8}{'fallback':>10}"]
    for name, _ in BANDS:
        b = bands[name]
        lines.append(f"{name:<9}{b['n']:>5}{100 * b['rr']:>7.1f}%{100 * b['tight_rr']:>9.1f}%"
                     f"{b['median_rre_deg']:>14.2f}{b['median_rte_m']:>12.3f}{1000 * b['median_time_s']:>12.0f}"
                     f"{100 * b['claim_agreement']:>11.1f}%{percent(b.get('claim_precision'), 11)}"
                     f"{percent(b.get('inlier_ratio'), 6)}{percent(b.get('fmr'), 7)}{b.get('fallbacks', 0):>10}")
    return "\n".join(lines)
