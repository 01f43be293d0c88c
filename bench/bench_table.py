"""The bench's summary per overlap band and its table, from the C++ tools'
(src/tools/bench_table.cpp, through cmhanet_py), so tables of the peers and ours
are made by one implementation. A peer that reports no correspondences (Open3D)
has IR and FMR null and shown as '-'."""
import json

import cmhanet_py


def summarise(records):
    return json.loads(cmhanet_py.summarise_bench(json.dumps(records)))


def format_table(method, bands):
    return cmhanet_py.format_bench_table(method, json.dumps(bands)).rstrip("\n")
