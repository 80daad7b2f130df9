"""The one line under a README table that says where and when its figures were measured."""
import datetime
import os
import re


def cpu_description(cpuinfo="/proc/cpuinfo"):
    """'<model name>, N vCPUs[, AVX-512]' of this machine, from /proc/cpuinfo."""
    try:
        with open(cpuinfo, encoding="utf-8") as f:
            text = f.read()
    except OSError:
        return f"{os.cpu_count()} CPUs"
    model = re.search(r"^model name\s*:\s*(.+)$", text, re.M)
    flags = re.search(r"^flags\s*:\s*(.+)$", text, re.M)
    parts = [model.group(1).strip() if model else "unknown CPU", f"{os.cpu_count()} vCPUs"]
    if flags and "avx512f" in flags.group(1).split():
        parts.append("AVX-512")
    return ", ".join(parts)


def driver_description(info_text):
    """The device and driver of `vkpose info` output: 'llvmpipe (...) (CPU), driver ...'."""
    device = re.search(r"^selected device \d+: (.+)$", info_text, re.M)
    driver = re.search(r"^\s*Vulkan [\d.]+, (driver .+?)(?: \(id \d+\))?$", info_text, re.M)
    return ", ".join(m.group(1).strip() for m in (device, driver) if m)


def host_line(tool, host=None, info_text=None, date=None, note=None):
    """'Measured by `tool` on HOST[; DEVICE], DATE[; NOTE].' in one line."""
    where = host or cpu_description()
    if info_text:
        device = driver_description(info_text)
        if device:
            where += "; " + device
    when = date or datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    line = f"Measured by `{tool}` on {where}, {when}"
    return line + (f"; {note}." if note else ".")


def add_arguments(parser):
    """The options every table script takes for its host line."""
    parser.add_argument("--info", help="output of `vkpose info` on the measuring machine (device and driver)")
    parser.add_argument("--host", help="the machine, instead of this one's /proc/cpuinfo")
    parser.add_argument("--date", help="the date of the run (default: today, UTC)")
    parser.add_argument("--note", help="what else a reader must know, e.g. that the machine was loaded")


def from_arguments(args, tool):
    info = None
    if args.info:
        with open(args.info, encoding="utf-8") as f:
            info = f.read()
    return host_line(tool, args.host, info, args.date, args.note)
