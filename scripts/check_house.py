#!/usr/bin/env python3
"""Keeps the house: no source file over 800 lines, no function over 120 lines, every test file's
own helpers in an anonymous namespace, under names no other test file of its area uses.

Usage: check_house.py [ROOT]   (ROOT defaults to the repository this script is in)

Scans the .h and .cc files under ROOT/{recon,sim,hw,app,bench} for the lengths (tests/ is not
scanned for them), and the *_test.cc files under ROOT/tests for what they define at namespace
scope, and prints one line per violation, "path:line: what", then exits 1; exits 0 when there is
none.

Test files share a program with the other test files of their area (tests/CMakeLists.txt), so a
helper of theirs defined outside an anonymous namespace (a function, a class, a variable) could be
merged by the linker with another file's helper of the same name, silently (an ODR violation).
Outside anonymous namespaces a test file may hold only the tests themselves (TEST, TEST_F,
TEST_P, TYPED_TEST, INSTANTIATE_TEST_SUITE_P, ...), using-declarations, namespace aliases and
static_asserts.

The unity build (FORCECAP_UNITY_BUILD) compiles several test files of an area (tests/recon,
tests/sim, ...) as one source, where their anonymous namespaces are one namespace and what one
file declares reaches the files after it. So, within an area (stricter than needed: a unity
source holds the files of one test program), no two test files may declare the same file-local
name (a function, a variable, each declarator of a declaration, a class, an enum and an unscoped
enum's enumerators, an alias: a function with another signature would silently overload the
other file's, the rest fails to compile), nor one that a test header of the area or of tests/
declares in any namespace (stricter than needed for a header's sub-namespace: an earlier file of
the source may include the header, and a file-local name would hide or overload its name), a
using-declaration counting as a declaration of its name unless both name the same entity (looked
up from the enclosing namespaces outward); and a test file may hold no using-directive at
namespace scope and no #define or #pragma but #pragma once (they reach every file after it; the
files tests/CMakeLists.txt compiles alone, solo_test_files, may). Operators and gtest's PrintTo
overload on their argument types and are exempt. Not read: headers a test file includes from
another area or from the libraries, and a named namespace nested in an anonymous one (its names
are taken as the anonymous one's).

The sanitizer build gives the fuzzers' coverage instrumentation only to the library sources in
CMakeLists.txt's forcecap_fuzzed_sources, so a project header a fuzz target (tests/fuzz/*_fuzz.cc)
includes must have its own .cc, where one exists, in that list; every file the list names must
exist, and the list must exist while there are fuzz targets.

A file's length is its number of lines. A function's length is the number of lines from its
opening brace to its closing brace. Functions are found by matching braces at namespace and class
scope after comments, string and character literals and preprocessor lines are blanked out; a
lambda is part of the function it is written in, and a lambda at namespace scope counts as a
function of its own.
"""
import os
import re
import sys

MAX_FILE_LINES = 800
MAX_FUNCTION_LINES = 120
AREAS = ("recon", "sim", "hw", "app", "bench")
CLASS_KEYWORDS = re.compile(r"\b(class|struct|union|enum)\b")
AFTER_PARAMS = {"const", "noexcept", "override", "final", "mutable", "volatile", "try"}


def blank(text, directives=None):
    """text with comments, literals and preprocessor lines replaced by spaces (newlines kept);
    each preprocessor line's (line number, text) is appended to directives when it is a list."""
    out = []
    i, n = 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and c == "#":
            # a preprocessor line, with its backslash continuations
            start = i
            while i < n and not (text[i] == "\n" and text[i - 1] != "\\"):
                out.append("\n" if text[i] == "\n" else " ")
                i += 1
            if directives is not None:
                directives.append((text.count("\n", 0, start) + 1, text[start:i]))
            continue
        if c == "/" and text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
            continue
        if c == "/" and text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            out.extend("\n" if ch == "\n" else " " for ch in text[i:end])
            i = end
            continue
        m = re.match(r'(?:u8|[uUL])?R"([^()\\ ]{0,16})\(', text[i:i + 24]) if c in 'uULR' else None
        if m and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            close = ")" + m.group(1) + '"'
            end = text.find(close, i + m.end())
            end = n if end < 0 else end + len(close)
            out.extend("\n" if ch == "\n" else " " for ch in text[i:end])
            out[-1:] = ['"']  # keep one quote so the header text stays a token apart
            i = end
            continue
        if c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():
                out.append(" ")  # a digit separator (1'000), not a character literal
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c)
            out.extend(" " for _ in range(i + 1, min(j, n)))
            if j < n and text[j] == c:
                out.append(c)
                j += 1
            i = j
            continue
        out.append(c)
        line_start = c == "\n" or (line_start and c in " \t")
        i += 1
    return "".join(out)


def strip_template(header):
    """header without a leading template <...> parameter list."""
    h = header.lstrip()
    while h.startswith("template"):
        k = h.find("<")
        if k < 0:
            return h
        depth = 0
        for j in range(k, len(h)):
            if h[j] == "<":
                depth += 1
            elif h[j] == ">":
                depth -= 1
                if depth == 0:
                    h = h[j + 1:].lstrip()
                    break
        else:
            return h
    return h


def classify(header):
    """What a '{' opens, from the text before it: namespace, class, function or other."""
    h = strip_template(re.sub(r"\s+", " ", header)).strip()
    h = re.sub(r"^(public|protected|private)\s*:\s*", "", h)
    if re.match(r"^(inline )?namespace\b", h) or re.match(r'^extern\s*"?\s*"?$', h) or h == "":
        return "namespace" if h else "other"
    paren = h.find("(")
    before = h if paren < 0 else h[:paren]
    if CLASS_KEYWORDS.search(before):
        return "other" if re.search(r"\benum\b", before) else "class"
    eq = re.search(r"(?<!operator)(?<![=!<>])=(?!=)", before)
    if eq:
        # a lambda, with or without a parameter list: "= [&](int y) mutable -> int", "= [] "
        lam = re.search(r"\[[^\]]*\]\s*(\(.*\))?[\w\s>-]*$", h[eq.end():])
        return "function" if lam else "other"
    if ")" in h:
        return "function"
    return "other"


def function_name(header):
    h = strip_template(re.sub(r"\s+", " ", header))
    m = re.search(r"(operator\s*\S+?|~?[A-Za-z_][\w:~]*)\s*\(", h)
    return m.group(1) if m else h.strip()[:40]


def in_init_list(header):
    """True when header is a constructor's signature followed by ':' and a member-init list."""
    depth = 0
    seen_params = False
    i = 0
    while i < len(header):
        c = header[i]
        if c == "(":
            depth += 1
        elif c == ")":
            depth -= 1
            if depth == 0:
                seen_params = True
        elif c == ":" and depth == 0 and seen_params:
            if header.startswith("::", i):
                i += 2
                continue
            return True
        i += 1
    return False


def matching_brace(code, i):
    """Index of the '}' that closes the '{' at code[i] (len(code) when it is never closed)."""
    depth = 0
    for j in range(i, len(code)):
        if code[j] == "{":
            depth += 1
        elif code[j] == "}":
            depth -= 1
            if depth == 0:
                return j
    return len(code)


def scan_functions(text):
    """(name, header line, body lines) for each function at namespace or class scope."""
    code = blank(text)
    found = []
    stack = []  # kinds of the open braces at namespace/class scope
    header, header_line = "", None
    line = 1
    i, n = 0, len(code)
    while i < n:
        c = code[i]
        if c == "\n":
            line += 1
            header += " "
        elif c == "{":
            if in_init_list(header) and re.search(r"[\w>]\s*$", header) and \
                    re.search(r"(\w+)\s*$", header).group(1) not in AFTER_PARAMS:
                # a member initialised with braces in a constructor's init list
                j = matching_brace(code, i)
                header += code[i:j + 1]
                line += code[i:j + 1].count("\n")
                i = j + 1
                continue
            kind = classify(header)
            if kind in ("namespace", "class"):
                stack.append(kind)
            else:
                # skip to the matching brace: a function body (lambdas included) or an initializer
                start_line = line
                j = matching_brace(code, i)
                line += code[i:j + 1].count("\n")
                if kind == "function":
                    found.append((function_name(header), header_line or start_line,
                                  line - start_line + 1))
                i = j
            header, header_line = "", None
        elif c == "}":
            if stack:
                stack.pop()
            header, header_line = "", None
        elif c == ";":
            header, header_line = "", None
        else:
            if header_line is None and not c.isspace():
                header_line = line
            header += c
        i += 1
    return found


TEST_MACRO = re.compile(
    r"^(TEST|TEST_F|TEST_P|TYPED_TEST|TYPED_TEST_P)\s*\(")
NAMESPACE_SCOPE_ALLOWED = re.compile(
    r"^(TEST|TEST_F|TEST_P|TYPED_TEST|TYPED_TEST_P|TYPED_TEST_SUITE|TYPED_TEST_SUITE_P|INSTANTIATE_TEST_SUITE_P|"
    r"INSTANTIATE_TYPED_TEST_SUITE_P|REGISTER_TYPED_TEST_SUITE_P|GTEST_ALLOW_\w+)\s*\(|"
    r"^(using|namespace|static_assert)\b")


def namespace_scope_statements(text):
    """(line, text, namespaces, body) of each statement at namespace scope: a declaration ending
    in ';' (body None) or a definition with a body (body: the text between its braces, blanked).
    namespaces: the open namespace-like braces around it, each its name ("a::b" for namespace
    a::inline b), "" for an anonymous namespace, "extern" for an extern "C" block."""
    code = blank(text)
    stack = []
    header, header_line = "", None
    line = 1
    i, n = 0, len(code)
    while i < n:
        c = code[i]
        if c == "\n":
            line += 1
            header += " "
        elif c == "{":
            h = re.sub(r"\s+", " ", header).strip()
            if re.match(r"^(inline )?namespace\b[^=]*$", h):
                # namespace {, namespace a::b {, namespace a::inline b {, namespace [[x]] n {
                rest = re.sub(r"^(inline )?namespace\s*(\[\[[^\]]*\]\]\s*)?", "", h)
                stack.append(re.sub(r"\binline\b|\s+", "", rest))
            elif re.match(r'^extern\s*"\s*"$', h):
                stack.append("extern")  # an extern "C" block: its contents are read
            else:
                j = matching_brace(code, i)
                yield header_line or line, h, list(stack), code[i + 1:j]
                line += code[i:j + 1].count("\n")
                i = j + 1
                # the rest of the statement (struct S {...} s; a brace initializer's ';')
                while i < n and code[i] in " \t\n;":
                    line += code[i] == "\n"
                    i += 1
                header, header_line = "", None
                continue
            header, header_line = "", None
        elif c == "}":
            if stack:
                stack.pop()
            header, header_line = "", None
        elif c == ";":
            h = re.sub(r"\s+", " ", header).strip()
            if h:
                yield header_line or line, h, list(stack), None
            header, header_line = "", None
        else:
            if header_line is None and not c.isspace():
                header_line = line
            header += c
        i += 1


def scan_namespace_definitions(text):
    """(line, text) of each declaration at named-namespace scope, outside every anonymous one."""
    found = []
    for at, h, namespaces, body in namespace_scope_statements(text):
        if "" in namespaces:
            continue
        # a definition with a body: only the test macros may have one out here
        allowed = TEST_MACRO if body is not None else NAMESPACE_SCOPE_ALLOWED
        if not allowed.match(h):
            found.append((at, h))
    return found


def split_top_level(text, sep=","):
    """text split at each sep outside (), [], {} and <> (a template argument list)."""
    parts, depth, start = [], 0, 0
    for k, ch in enumerate(text):
        if ch in "([{<":
            depth += 1
        elif ch in ")]}>" and depth > 0:
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append(text[start:k])
            start = k + 1
    parts.append(text[start:])
    return parts


def declared_names(header, body=""):
    """The names a namespace-scope statement declares: [] for directives, tests, an out-of-class
    member, a function's parameters; every declarator of a variable declaration (int a = 1, b;),
    an alias declaration's name (using X = ...), an enum's name and, for an unscoped enum, its
    enumerators (from body, the text between its braces); for a using-declaration (using a::b;)
    [(name, the entity as written)]."""
    h = strip_template(re.sub(r"\s+", " ", header)).strip()
    if not re.match(r"^[A-Za-z_:\[]", h):
        return []  # the rest of an expression (a macro argument list's second brace initializer)
    m = re.match(r"^using (typename )?((::)?[\w:]*::)(\w+)$", h)
    if m:
        return [(m.group(4), m.group(2) + m.group(4))]
    m = re.match(r"^using (\w+)\s*=", h)
    if m:
        return [m.group(1)]
    if NAMESPACE_SCOPE_ALLOWED.match(h) or re.match(r"^extern\b", h):
        return []
    m = re.match(r"^(struct|class|union|enum( class| struct)?)\b\s*(\[\[[^\]]*\]\]\s*)?(\w*)", h)
    if m:
        names = [m.group(4)] if m.group(4) and "::" not in h[:m.end() + 2] else []
        if m.group(1) == "enum":  # an unscoped enum's enumerators are names of the namespace
            for item in split_top_level(body):
                e = re.match(r"\s*([A-Za-z_]\w*)", item)
                if e:
                    names.append(e.group(1))
        return names
    names = []
    for k, part in enumerate(split_top_level(h)):
        part = part.strip()
        paren, eq = part.find("("), part.find("=")
        if paren >= 0 and (eq < 0 or paren < eq):
            m = re.search(r"(::\s*)?(operator\s*\S+?|~?[A-Za-z_]\w*)\s*\($", part[:paren + 1])
            if m and not m.group(1) and not m.group(2).startswith("operator"):
                names.append(m.group(2))  # operators and PrintTo overload on their argument types
            if k == 0 and not names:
                return []
            continue
        m = re.search(r"(::\s*)?(\w+)\s*(\[[^\]]*\]\s*)*$", part if eq < 0 else part[:eq].rstrip())
        if m and not m.group(1):
            names.append(m.group(2))  # an out-of-class static member (A::k = 1) is not one
    return names


def scan_file_local_names(text, header=False):
    """(line, name, entity) of each declaration at namespace scope that a unity source can bring
    together with another file's: in a test file, what its anonymous namespaces declare (entity
    None) and its using-declarations (entity: the qualified name they refer to, resolved from
    the enclosing named namespaces), plus (line, "using namespace X", None) for each
    using-directive; in a test header (header=True), every namespace-scope declaration, with its
    qualified name as the entity."""
    found = []
    for at, h, namespaces, body in namespace_scope_statements(text):
        if body is not None and TEST_MACRO.match(h):
            continue
        if re.match(r"^using namespace\b", h):
            found.append((at, h, None))
            continue
        path = [x for x in namespaces if x and x != "extern"]
        for name in declared_names(h, body or ""):
            if isinstance(name, tuple):
                name, written = name
                found.append((at, name, resolutions(written, path)))
            elif name != "PrintTo":
                if header:
                    found.append((at, name, frozenset(["::".join(path + [name])])))
                elif "" in namespaces:
                    found.append((at, name, None))
    return found


def resolutions(written, path):
    """What a using-declaration's qualified name (a::b) can refer to from inside the named
    namespaces path (["forcecap", "app"]): looked up from the innermost enclosing namespace
    outward, so any of forcecap::app::a::b, forcecap::a::b, a::b (or ::a::b, absolute)."""
    if written.startswith("::"):
        return frozenset([written[2:]])
    flat = [part for name in path for part in name.split("::")]
    scopes = ["::".join(flat[:k]) for k in range(len(flat), -1, -1)]
    return frozenset((scope + "::" if scope else "") + written for scope in scopes)


def cmake_list(root, cmake_file, name):
    """The words of a set(name ...) list in root/cmake_file, comments dropped first; None when the
    file or the list is missing."""
    path = os.path.join(root, cmake_file)
    if not os.path.exists(path):
        return None
    with open(path, encoding="utf-8") as f:
        text = re.sub(r"#[^\n]*", "", f.read())
    m = re.search(r"set\(" + re.escape(name) + r"\s+([^)]*)\)", text)
    return set(m.group(1).split()) if m else None


def solo_test_files(root):
    """The test files tests/CMakeLists.txt compiles alone, never in a unity source (its
    solo_test_files list: pipeline_test.cc defines EIGEN_RUNTIME_NO_MALLOC before Eigen)."""
    names = cmake_list(root, os.path.join("tests", "CMakeLists.txt"), "solo_test_files") or ()
    return {"tests/" + name for name in names}


def check_unity_names(files, headers, solo=frozenset()):
    """files: [(rel path, text)] of one test area's *_test.cc, headers: the test headers they may
    include. The area's test files are compiled together in unity sources (tests/CMakeLists.txt),
    where every file's anonymous namespace is one namespace and what a file defines reaches the
    files after it. Refused: a file-local name two test files declare (the same signature fails
    to compile, another silently overloads), one a test header declares (the header, included by
    an earlier file of the source, would be hidden by it or overloaded), unless both are
    using-declarations of the same entity or the header's own; a using-directive at namespace
    scope; a #define (it reaches the next files), except in a file compiled alone."""
    problems = []
    declared = {}  # name -> qualified name -> the first test header declaring it
    for rel, text in headers:
        for _, name, entity in scan_file_local_names(text, header=True):
            declared.setdefault(name, {}).setdefault(next(iter(entity)), rel)
    first = {}  # name -> (test file, the entity of a using-declaration or None)
    for rel, text in files:
        if rel not in solo:
            directives = []
            blank(text, directives)
            for k, directive in directives:
                m = re.match(r"^#\s*(define|pragma)\b(?!\s+once\b)", directive)
                if m:
                    problems.append(f"{rel}:{k}: a #{m.group(1)} in a test file reaches the next test "
                                    f"files of a unity source (a constant or a function instead)")
        seen = set()
        for at, name, entity in scan_file_local_names(text):
            if name.startswith("using namespace"):
                problems.append(f"{rel}:{at}: '{name}' at namespace scope would reach the next test "
                                f"files of a unity source (name what it uses: using a::b;)")
                continue
            if name in seen:
                continue
            seen.add(name)
            if name in declared and (entity is None or not entity & declared[name].keys()):
                problems.append(f"{rel}:{at}: '{name}' is also declared in "
                                f"{sorted(declared[name].values())[0]} (an earlier test file of a "
                                f"unity source may include it: give it a name of its own)")
            elif name not in first:
                first[name] = (rel, entity)
            elif entity is None or first[name][1] is None or not entity & first[name][1]:
                # two using-declarations of one entity are one declaration; anything else clashes
                problems.append(f"{rel}:{at}: '{name}' is also declared file-locally in "
                                f"{first[name][0]} (one unity source can hold both files: give it a "
                                f"name of its own)")
    return problems


def check_tests(root):
    problems = []
    base = os.path.join(root, "tests")
    by_area, headers_of = {}, {}  # area -> its test files / its headers ("" for tests/ itself)
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames.sort()
        for name in sorted(filenames):
            if not name.endswith(("_test.cc", ".h")):
                continue
            path = os.path.join(dirpath, name)
            rel = os.path.relpath(path, root)
            with open(path, encoding="utf-8", errors="replace") as f:
                text = f.read()
            area = "" if dirpath == base else os.path.relpath(dirpath, base).split(os.sep)[0]
            if name.endswith(".h"):
                headers_of.setdefault(area, []).append((rel, text))
                continue
            for at, what in scan_namespace_definitions(text):
                problems.append(f"{rel}:{at}: '{what[:60]}' is defined outside an anonymous "
                                f"namespace (a test file's helpers must be file-local)")
            by_area.setdefault(area, []).append((rel, text))
    solo = solo_test_files(root)
    for area in sorted(by_area):
        headers = headers_of.get("", []) + headers_of.get(area, [])
        problems.extend(check_unity_names(by_area[area], headers, solo))
    return problems


def check_fuzzed_sources(root):
    """The fuzz targets (tests/fuzz/*_fuzz.cc) against CMakeLists.txt's forcecap_fuzzed_sources:
    the list must exist while there are fuzz targets, every file it names must exist, and each
    project header a target includes ("recon/...", "sim/...", "hw/...", "app/...") must have its
    own .cc, where one exists, in it. Only that .cc is checked: the other files a parser lives in
    (a header's functions defined in a second file, the code they call) are the list's own
    reading."""
    base = os.path.join(root, "tests", "fuzz")
    targets = sorted(n for n in os.listdir(base) if n.endswith("_fuzz.cc")) if os.path.isdir(base) else []
    listed = cmake_list(root, "CMakeLists.txt", "forcecap_fuzzed_sources")
    if listed is None:
        return [f"CMakeLists.txt:1: no forcecap_fuzzed_sources list, and tests/fuzz has "
                f"{len(targets)} fuzz targets"] if targets else []
    problems = [f"CMakeLists.txt:1: forcecap_fuzzed_sources names {source}, which does not exist"
                for source in sorted(listed) if not os.path.exists(os.path.join(root, source))]
    for name in targets:
        with open(os.path.join(base, name), encoding="utf-8", errors="replace") as f:
            for at, line in enumerate(f, 1):
                m = re.match(r'\s*#\s*include\s+"((?:recon|sim|hw|app)/[^"]+)\.h"', line)
                if not m:
                    continue
                source = m.group(1) + ".cc"
                if os.path.exists(os.path.join(root, source)) and source not in listed:
                    problems.append(f"tests/fuzz/{name}:{at}: {source}, the included header's own "
                                    f"source, is not in forcecap_fuzzed_sources (CMakeLists.txt): "
                                    f"the fuzzer gets no coverage from it")
    return problems


def check(root):
    problems = check_tests(root) + check_fuzzed_sources(root)
    for area in AREAS:
        base = os.path.join(root, area)
        for dirpath, dirnames, filenames in os.walk(base):
            dirnames[:] = sorted(d for d in dirnames if d != "tests")
            for name in sorted(filenames):
                if not name.endswith((".h", ".cc")):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, root)
                with open(path, encoding="utf-8", errors="replace") as f:
                    text = f.read()
                lines = text.count("\n") + (0 if text.endswith("\n") or not text else 1)
                if lines > MAX_FILE_LINES:
                    problems.append(f"{rel}:{MAX_FILE_LINES + 1}: file has {lines} lines "
                                    f"(limit {MAX_FILE_LINES})")
                for fname, at, length in scan_functions(text):
                    if length > MAX_FUNCTION_LINES:
                        problems.append(f"{rel}:{at}: function '{fname}' is {length} lines "
                                        f"(limit {MAX_FUNCTION_LINES})")
    return problems


def main(argv):
    root = argv[1] if len(argv) > 1 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    problems = check(root)
    for p in problems:
        print(p)
    if problems:
        print(f"check_house: {len(problems)} violation(s)", file=sys.stderr)
        return 1
    print("check_house: every file within 800 lines, every function within 120, every test "
          "file's helpers file-local and named apart, every fuzz target's headers' sources instrumented")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
