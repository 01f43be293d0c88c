"""Summary of benchmark records per overlap band, identical to cmhanet_bench's
(src/tools/bench_table.cpp), so tables from both sides can be set side by side."""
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
            bands[name] = {"n": 0, "rr": 0.0, "tight_rr": 0.0, "median_rre_deg": 0.0,
                           "median_rte_m": 0.0, "median_time_s": 0.0, "claim_agreement": 0.0}
            continue
        bands[name] = {
            "n": n,
            "rr": sum(r["success"] for r in rows) / n,
            "tight_rr": sum(r.get("tight", False) for r in rows) / n,
            "median_rre_deg": statistics.median(r["rre_deg"] for r in rows),
            "median_rte_m": statistics.median(r["rte_m"] for r in rows),
            "median_time_s": statistics.median(r["time_s"] for r in rows),
            "claim_agreement": sum(r.get("claimed_success", r["success"]) == r["success"] for r in rows) / n,
        }
    return bands


def format_table(method, bands):
    lines = [f"method: {method}",
             f"{'overlap':<9}{'n':>5}{'RR':>8}{'tight RR':>10}{'med RRE(deg)':>14}{'med RTE(m)':>12}"
             f"{'med t(ms)':>12}{'claim ok':>12}"]
    for name, _ in BANDS:
        b = bands[name]
        lines.append(f"{name:<9}{b['n']:>5}{100 * b['rr']:>7.1f}%{100 * b['tight_rr']:>9.1f}%"
                     f"{b['median_rre_deg']:>14.2f}{b['median_rte_m']:>12.3f}{1000 * b['median_time_s']:>12.0f}"
                     f"{100 * b['claim_agreement']:>11.1f}%")
    return "\n".join(lines)
