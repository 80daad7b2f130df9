#!/usr/bin/python3
"""The README's accuracy and speed tables from the runs recorded in tools/readme_tables/runs/.

    tools/readme_tables/readme_tables.py               print both tables
    tools/readme_tables/readme_tables.py --check README.md
                                                       fail unless the README holds both as printed

runs/runs.json names each table's recorded `vkpose` output files, the `vkpose info` output of the
machine, the date and a note; to refresh a table, replace its run files, update runs.json and
paste the printed table into the README.
"""
import argparse
import json
import os
import sys

import accuracy_table
import host_line
import speed_table

RUNS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "runs")


def read(name):
    with open(os.path.join(RUNS, name), encoding="utf-8") as f:
        return f.read()


def host(entry, tool):
    return host_line.host_line(tool, entry.get("host"), read(entry["info"]), entry["date"], entry.get("note"))


def tables():
    runs = json.loads(read("runs.json"))
    acc = runs["accuracy"]
    accuracy = accuracy_table.table(accuracy_table.parse(read(acc["run"])), host(acc, "vkpose eval"))
    spd = runs["speed"]
    rows = [(label, speed_table.parse(read(name))) for name, label in spd["runs"]]
    return accuracy, speed_table.table(rows, host(spd, "vkpose bench"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--check", metavar="README", help="fail unless this file contains both tables")
    a = p.parse_args()
    try:
        accuracy, speed = tables()
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"readme_tables.py: {RUNS}: {e}")
    if not a.check:
        sys.stdout.write(accuracy + "\n" + speed)
        return
    with open(a.check, encoding="utf-8") as f:
        readme = f.read()
    missing = [name for name, t in (("accuracy", accuracy), ("speed", speed)) if t not in readme]
    if missing:
        sys.exit(f"readme_tables.py: {a.check} lacks the {' and '.join(missing)} table as "
                 "tools/readme_tables/readme_tables.py prints it")
    print(f"{a.check}: both tables match the recorded runs")


if __name__ == "__main__":
    main()
