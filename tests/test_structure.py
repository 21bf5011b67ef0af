"""The structure rules of issue 11, checked on the tracked files (`git ls-files`); fast, no build.

Rules (each test names the file and line of every violation):
- no `#[path = ...]` attribute in any .rs file;
- `allow(dead_code)` only under `fmi2/testkit/` (the shared test kit, whose items not every test
  binary uses);
- production code: the .rs files under `src/` of every crate (a folder with a Cargo.toml) except
  the test and measurement crates `fmi2/testkit`, `bench` and `fuzz`; whole files are counted,
  inline `#[cfg(test)]` modules included. No production file over 500 lines;
- no production function over 100 lines (from its `fn` line to its closing brace), unless one of
  the 3 lines above the `fn` line has a comment saying "one algorithm". Functions in inline
  `#[cfg(test)]` modules and in `macro_rules!` bodies are not counted;
- no module cycle inside a crate (lib, bin, test, bench, example and fuzz targets alike): the
  `crate::`, `super::`, `self::` paths of each file (in `use` trees and in code) are mapped to the
  top-level module they name, names the crate root imports or re-exports are followed to their
  module, and the edges between top-level modules must form no cycle (Tarjan). Not edges: `mod`
  declarations and anything between a top-level module and the crate root (the parent/child
  relation: the root declares, re-exports and dispatches), `$crate` in macros, and anything in
  comments or strings (intra-doc links);
- every crate root has `#![forbid(unsafe_code)]`, except `fmi2` (the FFI layer, which has
  `#![deny(unsafe_op_in_unsafe_fn)]` instead) and the crates that call C through raw pointers for
  testing or measuring: `fmi2/testkit`, `bench`, `fuzz`, and `design/blas-threads`, which holds
  the design's one C call (OpenBLAS's thread setter, no pointers). The FMU cdylib crates are not
  exempt: `export_fmi2!` expands to `unsafe` code of another crate's macro, which the lint does not flag;
- no reference to NOTES.md (a file outside the repository; docs/readings.md replaced it) in any
  tracked file but this one.
"""
import re
import subprocess
import tomllib
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
THIS = Path(__file__).resolve().relative_to(ROOT).as_posix()

MAX_FILE_LINES = 500
MAX_FN_LINES = 100
# Crates that may use `unsafe` besides fmi2: they drive C functions through raw pointers, or
# (design/blas-threads) hold the design's one C call, OpenBLAS's thread setter, so that
# ts-design forbids unsafe code.
UNSAFE_ALLOWED = {"fmi2/testkit", "bench", "fuzz", "design/blas-threads"}
NOT_PRODUCTION = {"fmi2/testkit", "bench", "fuzz"}


@lru_cache(maxsize=None)
def tracked():
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True)
    return [p for p in out.stdout.decode().split("\0") if p and (ROOT / p).is_file()]


def rust_files():
    return [p for p in tracked() if p.endswith(".rs")]


@lru_cache(maxsize=None)
def raw(path):
    return (ROOT / path).read_text(encoding="utf-8", errors="replace")


# --- a Rust lexer just good enough to blank comments, strings and chars -------------------------


def _blank(s):
    return re.sub(r"[^\n]", " ", s)


@lru_cache(maxsize=None)
def code(path):
    """The file with comments, string and char literals blanked (same length, same lines)."""
    return strip(raw(path))


def strip(src):
    """`src` with comments, string and char literals blanked (same length, same lines)."""
    out, i, n = [], 0, len(src)
    while i < n:
        c = src[i]
        nxt = src[i + 1] if i + 1 < n else ""
        if c == "/" and nxt == "/":
            j = src.find("\n", i)
            j = n if j < 0 else j
            out.append(_blank(src[i:j]))
            i = j
        elif c == "/" and nxt == "*":
            depth, j = 1, i + 2
            while j < n and depth:
                if src.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif src.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(_blank(src[i:j]))
            i = j
        elif c in "rbc" and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == "_")) and (
            m := re.match(r'(?:br|cr|r)(#*)"', src[i:i + 300])
        ):
            close = '"' + m.group(1)
            j = src.find(close, i + m.end())
            j = n if j < 0 else j + len(close)
            out.append('"' + _blank(src[i + 1:j - 1]) + '"')
            i = j
        elif c == '"' or (c in "bc" and nxt == '"' and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == "_"))):
            j = i + (1 if c == '"' else 2)
            while j < n and src[j] != '"':
                j += 2 if src[j] == "\\" else 1
            j += 1
            out.append('"' + _blank(src[i + 1:j - 1]) + '"')
            i = j
        elif c == "'":
            # A char literal ('a', '\n', '\u{1F}', '"'), else a lifetime or loop label.
            if nxt == "\\":
                j = src.find("'", i + 3 if src.startswith("\\'", i + 1) else i + 2)
                j = n if j < 0 else j + 1
            elif i + 2 < n and src[i + 2] == "'":
                j = i + 3
            else:
                out.append(c)
                i += 1
                continue
            out.append("'" + _blank(src[i + 1:j - 1]) + "'")
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def line_of(text, pos):
    return text.count("\n", 0, pos) + 1


def matching(text, open_pos):
    """Position just after the bracket that closes the one at `open_pos`."""
    pairs = {"{": "}", "(": ")", "[": "]"}
    o, c = text[open_pos], pairs[text[open_pos]]
    depth = 0
    for j in range(open_pos, len(text)):
        if text[j] == o:
            depth += 1
        elif text[j] == c:
            depth -= 1
            if depth == 0:
                return j + 1
    return len(text)


def masked(text, regions):
    chars = list(text)
    for a, b in regions:
        for k in range(a, b):
            if chars[k] != "\n":
                chars[k] = " "
    return "".join(chars)


def macro_bodies(text):
    return [(m.start(), matching(text, m.end() - 1))
            for m in re.finditer(r"\bmacro_rules!\s*\w+\s*[{(\[]", text)]


def cfg_test_modules(text):
    pat = r"#\[cfg\(test\)\]\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([^)]*\))?\s+)?mod\s+\w+\s*\{"
    return [(m.start(), matching(text, m.end() - 1)) for m in re.finditer(pat, text)]


# --- crates and their files -----------------------------------------------------------------------


@lru_cache(maxsize=None)
def crate_dirs():
    return sorted(str(Path(p).parent.as_posix()) for p in tracked() if Path(p).name == "Cargo.toml")


def crate_of(path):
    """The innermost crate folder holding `path` ("." for the root package)."""
    inner = [d for d in crate_dirs() if d != "." and path.startswith(d + "/")]
    return max(inner, key=len) if inner else "."


def production_files():
    out = []
    for p in rust_files():
        d = crate_of(p)
        prefix = "src/" if d == "." else d + "/src/"
        if d not in NOT_PRODUCTION and p.startswith(prefix):
            out.append(p)
    return out


@lru_cache(maxsize=None)
def crate_roots():
    """(crate folder, root file, kind) of every lib, bin, test, bench and example target."""
    files = set(rust_files())
    roots = []
    for d in crate_dirs():
        base = "" if d == "." else d + "/"
        manifest = tomllib.loads(raw(base + "Cargo.toml"))
        explicit = []
        lib = manifest.get("lib", {}).get("path")
        if lib:
            explicit.append((lib, "lib"))
        for kind in ("bin", "test", "bench", "example"):
            for t in manifest.get(kind, []):
                if "path" in t:
                    explicit.append((t["path"], kind))
        for rel, kind in explicit:
            if base + rel in files:
                roots.append((d, base + rel, kind))
        auto = [(base + "src/lib.rs", "lib"), (base + "src/main.rs", "bin")]
        for p in files:
            if not p.startswith(base) or crate_of(p) != d:
                continue
            rest = p[len(base):]
            for folder, kind in (("src/bin", "bin"), ("tests", "test"), ("benches", "bench"),
                                 ("examples", "example")):
                if re.fullmatch(re.escape(folder) + r"/[^/]+\.rs", rest) or re.fullmatch(
                        re.escape(folder) + r"/[^/]+/main\.rs", rest):
                    auto.append((p, kind))
        known = {r for _, r, _ in roots}
        roots += [(d, p, k) for p, k in auto if p in files and p not in known]
    return roots


def module_tree(root_file):
    """{file: module path (tuple)} of the crate rooted at `root_file`, following `mod x;`."""
    files = set(rust_files())
    tree = {}

    def walk(path, modpath, child_dir):
        tree[path] = modpath
        text = code(path)
        inline = [(m.start(), matching(text, m.end() - 1), m.group(1))
                  for m in re.finditer(r"\bmod\s+(\w+)\s*\{", text)]
        for m in re.finditer(r"\bmod\s+(\w+)\s*;", text):
            nest = [name for a, b, name in inline if a < m.start() < b]
            sub = "/".join([child_dir, *nest, m.group(1)])
            for cand in (sub + ".rs", sub + "/mod.rs"):
                if cand in files and cand not in tree:
                    walk(cand, modpath + tuple(nest) + (m.group(1),), str(Path(cand).parent.as_posix())
                         if cand.endswith("/mod.rs") else cand[:-3])
                    break

    walk(root_file, (), str(Path(root_file).parent.as_posix()))
    return tree


# --- `use` trees ----------------------------------------------------------------------------------


def expand_use(tree):
    """`a::{b, c::{d as e}, f::*}` -> [(["a","b"], "b"), (["a","c","d"], "e"), (["a","f","*"], "*")]."""
    toks = re.findall(r"::|[{},*]|\w+", tree)
    pos = 0

    def parse(prefix):
        nonlocal pos
        out = []
        path = list(prefix)
        while pos < len(toks):
            t = toks[pos]
            if t == "::":
                pos += 1
            elif t == "{":
                pos += 1
                while pos < len(toks) and toks[pos] != "}":
                    out += parse(path)
                    if pos < len(toks) and toks[pos] == ",":
                        pos += 1
                pos += 1
                return out
            elif t in (",", "}"):
                break
            elif t == "as":
                alias = toks[pos + 1]
                pos += 2
                out.append((path, alias))
                return out
            else:
                path = path + [t]
                pos += 1
        if path != list(prefix) or not out:
            if path:
                out.append((path, path[-1] if path[-1] != "self" else (path[-2] if len(path) > 1 else "self")))
        return out

    return parse([])


USE_DECL = re.compile(r"\b(pub(?:\s*\([^)]*\))?\s+)?use\s+([^;]*);")
PATH_REF = re.compile(r"(?<![\w$])(crate|super|self)((?:\s*::\s*\w+)+)")


def module_graph(root_file):
    """Edges between the top-level modules of one crate: {(from, to): (file, line)}."""
    tree = module_tree(root_file)
    root_text = code(root_file)
    children = set()
    for p, mp in tree.items():
        if len(mp) == 1:
            children.add(mp[0])
    for m in re.finditer(r"\bmod\s+(\w+)\s*\{", masked(root_text, macro_bodies(root_text))):
        children.add(m.group(1))
    ROOTMOD = "(crate root)"

    # Names the root brings in with `use`: name -> absolute path (a list of segments).
    aliases = {}
    for m in USE_DECL.finditer(root_text):
        for path, name in expand_use(m.group(2)):
            if path and path[0] in ("crate", "self"):
                path = path[1:]
            aliases[name] = path

    def top_of(abs_path, seen=()):
        """The top-level module an absolute path (from the crate root) lands in, or None if it
        leaves the crate."""
        if not abs_path:
            return ROOTMOD
        head = abs_path[0]
        if head in children:
            return head
        if head in aliases and head not in seen:
            target = aliases[head]
            if target and (target[0] in children or target[0] in aliases):
                return top_of(target + abs_path[1:], seen + (head,))
            return None  # re-export of another crate
        return ROOTMOD

    def resolve(segs, modpath):
        """Absolute path of `segs` (crate/super/self-relative) used inside module `modpath`."""
        here = list(modpath)
        if segs[0] == "crate":
            return segs[1:]
        while segs and segs[0] in ("super", "self"):
            if segs[0] == "super":
                here = here[:-1]
            segs = segs[1:]
        return here + segs

    edges = {}
    for path, modpath in tree.items():
        text = code(path)
        text = masked(text, macro_bodies(text))
        text = re.sub(r"pub\s*\(\s*in\s+[^)]*\)", lambda m: _blank(m.group(0)), text)
        inline = [(m.start(), matching(text, m.end() - 1), m.group(1))
                  for m in re.finditer(r"\bmod\s+(\w+)\s*\{", text)]

        def module_at(pos):
            nest = [name for a, b, name in sorted(inline) if a < pos < b]
            return tuple(modpath) + tuple(nest)

        def add(pos, target_abs):
            src_mod = module_at(pos)
            src = src_mod[0] if src_mod else ROOTMOD
            dst = top_of(target_abs)
            if dst is not None and dst != src and ROOTMOD not in (src, dst):
                edges.setdefault((src, dst), (path, line_of(text, pos)))

        refs = []
        for m in USE_DECL.finditer(text):
            at_root = module_at(m.start()) == ()
            if m.group(1) and at_root:
                continue  # a re-export of the root: the crate's public surface, not a use
            for segs, _ in expand_use(m.group(2)):
                if not segs:
                    continue
                if segs[0] in ("crate", "super", "self"):
                    refs.append((m.start(), resolve(segs, module_at(m.start()))))
                elif at_root and segs[0] in children:
                    refs.append((m.start(), segs))
        text_no_use = USE_DECL.sub(lambda m: _blank(m.group(0)), text)
        for m in PATH_REF.finditer(text_no_use):
            segs = [m.group(1)] + re.findall(r"\w+", m.group(2))
            refs.append((m.start(), resolve(segs, module_at(m.start()))))
        if modpath == ():
            # The root's own code naming a child module (`table::describe(..)`).
            for m in re.finditer(r"(?<![\w:$])(\w+)\s*::", text_no_use):
                if m.group(1) in children and module_at(m.start()) == ():
                    refs.append((m.start(), [m.group(1)]))
        for pos, target in refs:
            add(pos, target)
    return edges


def cycles(edges):
    """Strongly connected components with more than one node (Tarjan)."""
    graph = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


# --- the rules ------------------------------------------------------------------------------------


def occurrences(paths, pattern, what):
    """`path:line: what` for every match of `pattern` in the code (comments, strings blanked)."""
    return [f"{p}:{line_of(code(p), m.start())}: {what}"
            for p in paths for m in re.finditer(pattern, code(p))]


def test_no_path_attribute():
    bad = occurrences(rust_files(), r"#!?\[\s*path\s*=", "#[path = ...]")
    assert not bad, "\n".join(bad)


def test_allow_dead_code_only_in_the_test_kit():
    outside = [p for p in rust_files() if not p.startswith("fmi2/testkit/")]
    bad = occurrences(outside, r"#!?\[\s*allow\s*\([^)]*\bdead_code\b",
                      "allow(dead_code) outside fmi2/testkit/")
    assert not bad, "\n".join(bad)


def test_no_production_file_over_500_lines():
    bad = []
    for p in production_files():
        n = raw(p).count("\n") + (0 if raw(p).endswith("\n") else 1)
        if n > MAX_FILE_LINES:
            bad.append(f"{p}:1: {n} lines (limit {MAX_FILE_LINES})")
    assert not bad, "\n".join(bad)


def long_functions(src):
    """(line, name, length) of every function of the source `src` over the limit without the
    comment."""
    text = strip(src)
    text = masked(text, macro_bodies(text) + cfg_test_modules(text))
    lines = src.split("\n")
    out = []
    for m in re.finditer(r"\bfn\s+(\w+)", text):
        depth, j = 0, m.end()
        while j < len(text):
            ch = text[j]
            if ch in "([":
                depth += 1
            elif ch in ")]":
                depth -= 1
            elif depth == 0 and ch in "{;":
                break
            j += 1
        if j >= len(text) or text[j] == ";":
            continue  # a declaration without a body
        start, end = line_of(text, m.start()), line_of(text, matching(text, j) - 1)
        length = end - start + 1
        if length <= MAX_FN_LINES:
            continue
        above = lines[max(0, start - 4):start - 1]
        if any("//" in l and "one algorithm" in l.split("//", 1)[1].lower() for l in above):
            continue
        out.append((start, m.group(1), length))
    return out


def test_no_production_function_over_100_lines_unless_one_algorithm():
    bad = [f"{p}:{line}: fn {name} is {n} lines (limit {MAX_FN_LINES}; or a comment saying "
           f"why it is one algorithm in the 3 lines above it)"
           for p in production_files() for line, name, n in long_functions(raw(p))]
    assert not bad, "\n".join(bad)


def test_no_module_cycle_in_any_crate():
    bad = []
    for crate, root_file, kind in crate_roots():
        edges = module_graph(root_file)
        for comp in cycles(edges):
            members = set(comp)
            where = [f"    {a} -> {b}: {f}:{l}" for (a, b), (f, l) in sorted(edges.items())
                     if a in members and b in members]
            bad.append(f"{root_file} ({kind} of {crate}): modules {', '.join(comp)} form a cycle:\n"
                       + "\n".join(where))
    assert not bad, "\n".join(bad)


def test_only_fmi2_may_be_unsafe():
    bad = []
    for crate, root_file, kind in crate_roots():
        if kind not in ("lib", "bin") or crate in UNSAFE_ALLOWED:
            continue
        text = code(root_file)
        if crate == "fmi2":
            if not re.search(r"#!\[\s*deny\s*\(\s*unsafe_op_in_unsafe_fn\s*\)\s*\]", text):
                bad.append(f"{root_file}:1: no #![deny(unsafe_op_in_unsafe_fn)]")
        elif not re.search(r"#!\[\s*forbid\s*\(\s*unsafe_code\s*\)\s*\]", text):
            bad.append(f"{root_file}:1: no #![forbid(unsafe_code)] ({kind} of crate {crate})")
    assert not bad, "\n".join(bad)


def test_no_reference_to_notes_md():
    bad = []
    for p in tracked():
        if p == THIS:
            continue
        try:
            text = (ROOT / p).read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue  # binary
        for i, l in enumerate(text.split("\n"), 1):
            if "NOTES.md" in l:
                bad.append(f"{p}:{i}: {l.strip()[:100]}")
    assert not bad, "\n".join(bad)


# --- the checker checks itself on small inputs ----------------------------------------------------


def test_lexer_blanks_comments_strings_and_chars_but_not_lifetimes():
    src = ('fn a<\'x>(s: &\'x str) -> char { let _ = "}{ // "; let _ = r#"fn b() {"#; '
           "'{' } // fn c() {\n/* fn d() { /* nested */ } */ fn e() { '\\'' ; b'}' ; '\\u{7d}' }\n")
    text = strip(src)
    assert len(text) == len(src) and text.count("\n") == src.count("\n")
    assert re.findall(r"\bfn\s+(\w+)", text) == ["a", "e"]
    assert text.count("{") == text.count("}") == 2
    assert "'x" in text


def test_use_trees_expand_to_paths():
    assert expand_use("crate::{a::X, b::{c as d, e::*}, self}") == [
        (["crate", "a", "X"], "X"),
        (["crate", "b", "c"], "d"),
        (["crate", "b", "e", "*"], "*"),
        (["crate", "self"], "crate"),
    ]
    assert cycles({("a", "b"): 0, ("b", "c"): 0, ("c", "a"): 0, ("c", "d"): 0}) == [["a", "b", "c"]]
    assert cycles({("a", "b"): 0}) == []


def test_long_function_rule_counts_bodies_and_honours_the_comment():
    body = "    let x = 1;\n" * 101
    src = (f"fn long() {{\n{body}}}\n"
           f"// Newton's method: one algorithm, read top to bottom.\n#[inline]\nfn exempt() {{\n{body}}}\n"
           f"trait T {{ fn decl(&self); }}\n"
           f"macro_rules! m {{ () => {{ fn in_macro() {{\n{body}}} }}; }}\n"
           f"#[cfg(test)]\nmod tests {{\n    fn in_test() {{\n{body}}}\n}}\n"
           f"fn short() {{ let s = \"}}}}\"; }}\n")
    assert long_functions(src) == [(1, "long", 103)]
