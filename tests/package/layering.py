"""Dependencies point one way (docs/ARCHITECTURE.md, "Layers"):

    core <- engine <- models <- pipeline (src/) <- library (src/api) <- CLI and Python module

Checked three ways, each of which fails on one wrong-direction dependency:
  includes  no file includes a layer above its own; the CLI (src/cli/, src/main.cpp) and the Python
            module include only <vkpose/...>, core/ and src/cli/; core/ and models/ name no Vulkan
            header; inside engine/ the files (a .h and its .cpp taken as one) include each other
            without a cycle.
  targets   each layer is its own static library, and the build's link graph (CMake's file API
            reply in BUILD) has no library linking one of a layer above it.
  symbols   no library needs a symbol that only a library above it defines (nm).

usage: layering.py REPO BUILD
"""
import atexit
import json
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

# Layers from the bottom; a folder's files belong to the first prefix that matches.
LAYERS = ["core", "engine", "models", "pipeline", "library", "cli"]
FOLDERS = [("core/", "core"), ("engine/", "engine"), ("models/", "models"), ("src/api/", "library"),
           ("src/cli/", "cli"), ("src/python/", "cli"), ("src/main.cpp", "cli"), ("src/", "pipeline")]
TARGETS = {"vkpose_base": "core", "vkpose_engine": "engine", "vkpose_models": "models",
           "vkpose_pipeline": "pipeline", "vkpose_library": "library", "vkpose_cli": "cli"}
CLI_MAY_INCLUDE = ("core/", "src/cli/")
# The one include cycle engine/ still has, and why; the check fails once it is gone, so that the
# entry goes with it.
KNOWN_CYCLES = {
    frozenset({"engine/ops/gemm", "engine/ops/gemm_kernel"}):
        "the kernel takes its tile from GemmTiling (gemm.cpp), the op records the kernel; the "
        "per-device kernel preferences (issue 26 item 4) are to own the tile choice",
}
QUOTE_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
VULKAN_INCLUDE = re.compile(r'^\s*#\s*include\s+<vulkan/', re.M)
VULKAN_NAME = re.compile(r'\b(Vk[A-Z]\w*|VK_[A-Z0-9_]+|vk[A-Z]\w*)\b')


def layer_of(path):
    for prefix, layer in FOLDERS:
        if path.startswith(prefix):
            return layer
    return None


def sources(repo):
    for top in ("core", "engine", "models", "src"):
        for p in sorted((repo / top).rglob("*")):
            if p.suffix in (".h", ".cpp") and p.is_file():
                yield p.relative_to(repo).as_posix(), p.read_text(errors="replace")


def check_includes(repo):
    errors = []
    engine_graph = {}
    for rel, text in sources(repo):
        layer = layer_of(rel)
        rank = LAYERS.index(layer)
        for inc in QUOTE_INCLUDE.findall(text):
            target = layer_of(inc)
            if target is None:
                continue  # not a layer's file (tests/, generated headers)
            if layer == "cli":
                if not inc.startswith(CLI_MAY_INCLUDE):
                    errors.append(f"{rel} includes {inc}: the CLI and the Python module include only "
                                  f"<vkpose/...>, core/ and src/cli/")
            elif LAYERS.index(target) > rank:
                errors.append(f"{rel} ({layer}) includes {inc} ({target}, above)")
            if layer == "engine" and target == "engine":
                engine_graph.setdefault(rel.rsplit(".", 1)[0], set()).add(inc.rsplit(".", 1)[0])
        if layer in ("core", "models"):
            code = re.sub(r"//[^\n]*|/\*.*?\*/", "", text, flags=re.S)  # comments may name Vulkan
            vulkan = VULKAN_INCLUDE.search(code) or VULKAN_NAME.search(code)
            if vulkan:
                errors.append(f"{rel} names Vulkan ({vulkan.group(0).strip()}): {layer}/ knows no Vulkan types")
    found = cycles(engine_graph)
    for loop in found:
        if frozenset(loop) not in KNOWN_CYCLES:
            errors.append("engine/ include cycle: " + " -> ".join(loop + [loop[0]]))
    for known in KNOWN_CYCLES:
        if known not in {frozenset(loop) for loop in found}:
            errors.append("the known cycle " + " <-> ".join(sorted(known)) + " is gone: remove it from KNOWN_CYCLES")
    return errors


def cycles(graph):
    """The include cycles a depth-first search meets (a file's own header aside), as node lists."""
    found, state, stack = [], {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt == node:
                continue
            if state.get(nxt) == "open":
                found.append(stack[stack.index(nxt):])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node)
    return found


def file_api_reply(repo, build):
    """The build's codemodel reply. CMake reads file API queries when a run starts, so a build
    configured once has none yet (package_tests.cmake writes the query during that configure):
    then a scratch configure of the same sources, with the query in place first, gives the same
    library targets and links."""
    reply = build / ".cmake" / "api" / "v1" / "reply"
    if sorted(reply.glob("index-*.json")):
        return reply
    scratch = pathlib.Path(tempfile.mkdtemp(prefix="vkpose-layering-"))
    atexit.register(shutil.rmtree, scratch, True)
    query = scratch / ".cmake" / "api" / "v1" / "query"
    query.mkdir(parents=True)
    (query / "codemodel-v2").write_text("")
    subprocess.run(["cmake", "-S", str(repo), "-B", str(scratch), "-G", "Ninja", "-DVKPOSE_BUILD_TESTS=OFF",
                    "-DVKPOSE_BUILD_BENCHMARKS=OFF", "-DVKPOSE_BUILD_TOOLS=OFF", "-DVKPOSE_BUILD_PYTHON=OFF"],
                   check=True, capture_output=True)
    return scratch / ".cmake" / "api" / "v1" / "reply"


def codemodel_targets(repo, build):
    reply = file_api_reply(repo, build)
    index = sorted(reply.glob("index-*.json"))
    if not index:
        raise SystemExit(f"layering: no CMake file API reply in {reply}")
    codemodel = next(r for r in json.loads(index[-1].read_text())["objects"] if r["kind"] == "codemodel")
    model = json.loads((reply / codemodel["jsonFile"]).read_text())
    targets = {}
    for t in model["configurations"][0]["targets"]:
        targets[t["id"]] = json.loads((reply / t["jsonFile"]).read_text())
    return targets


def check_targets(repo, build):
    errors, libraries = [], {}
    targets = codemodel_targets(repo, build)
    by_name = {t["name"]: t for t in targets.values()}
    for name, layer in TARGETS.items():
        t = by_name.get(name)
        if t is None:
            errors.append(f"no target {name} for the {layer} layer")
            continue
        if t["type"] != "STATIC_LIBRARY":
            errors.append(f"{name} is a {t['type']}, not a static library")
        libraries[name] = build / t["artifacts"][0]["path"]
        for dep in t.get("dependencies", []):
            dep_name = targets[dep["id"]]["name"]
            if dep_name in TARGETS and LAYERS.index(TARGETS[dep_name]) > LAYERS.index(layer):
                errors.append(f"target {name} ({layer}) links {dep_name} ({TARGETS[dep_name]}, above)")
    return errors, libraries


def symbols(library, defined):
    args = ["nm", "-g", "--defined-only" if defined else "--undefined-only", str(library)]
    out = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    names = set()
    for line in out.splitlines():
        parts = line.split()
        # Strong definitions only (text, data, bss, read-only): an inline function or template
        # instantiation is defined wherever it is used and is no dependency.
        if defined and len(parts) == 3 and parts[1] in "TDBR":
            names.add(parts[2])
        elif not defined and len(parts) == 2 and parts[0] == "U":
            names.add(parts[1])
    return names


def check_symbols(libraries):
    errors = []
    order = sorted(libraries, key=lambda n: LAYERS.index(TARGETS[n]))
    defined = {n: symbols(libraries[n], True) for n in order}
    for i, low in enumerate(order):
        needed = symbols(libraries[low], False)
        for high in order[i + 1:]:
            up = sorted(needed & defined[high])
            if up:
                demangled = subprocess.run(["c++filt"], input="\n".join(up[:3]), capture_output=True,
                                           text=True).stdout.split("\n")
                errors.append(f"{low} ({TARGETS[low]}) needs {len(up)} symbol(s) of {high} "
                              f"({TARGETS[high]}, above), e.g. {'; '.join(d for d in demangled if d)}")
    return errors


def main():
    repo, build = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    errors = check_includes(repo)
    target_errors, libraries = check_targets(repo, build)
    errors += target_errors
    missing = [str(p) for p in libraries.values() if not p.exists()]
    if missing:
        errors.append("not built: " + ", ".join(missing))
    else:
        errors += check_symbols(libraries)
    for e in errors:
        print("layering: " + e, file=sys.stderr)
    if errors:
        return 1
    print(f"layering: ok ({len(libraries)} libraries, {' <- '.join(LAYERS)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
