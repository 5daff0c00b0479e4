#!/usr/bin/env python3
"""vff's size limits (issue 11): no source file over 500 lines, no function over 120.

Usage: check_sizes.py SOURCE_DIR
Reads src/, analysis/, reports/ and tests/ (C++ files), finds function bodies with a
brace-matching scan (comments, strings and raw strings removed first), and exits 1 naming
every file or function over its limit. A function body is a '{' whose header (the text since
the last ';', '{' or '}') holds a ')' and does not start with a control keyword; lambdas
inside a function count towards that function.
"""
import os
import re
import sys

MAX_FILE_LINES = 500
MAX_FUNCTION_LINES = 120
AREAS = ("src", "analysis", "reports", "tests")
CONTROL = re.compile(r"^(if|for|while|switch|catch|do|else|namespace|struct|class|enum|union|extern|return)\b")


def strip_comments_and_strings(src):
    """The text with comments and string/char literals blanked, newlines kept."""
    out, i, n = [], 0, len(src)
    while i < n:
        if src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
            continue
        if src.startswith("/*", i):
            j = src.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", src[i:j]))
            i = j
            continue
        m = re.match(r'R"([^(\s]*)\(', src[i:i + 40])
        if m and (i == 0 or not (src[i - 1].isalnum() or src[i - 1] == "_")):
            end = ")" + m.group(1) + '"'
            j = src.find(end, i)
            j = n if j < 0 else j + len(end)
            out.append(re.sub(r"[^\n]", " ", src[i:j]))
            i = j
            continue
        c = src[i]
        if c == '"' or (c == "'" and not (i > 0 and src[i - 1].isalnum())):
            j = i + 1
            while j < n and src[j] != c and src[j] != "\n":
                j += 2 if src[j] == "\\" else 1
            out.append(c + " " * (j - i - 1) + c)
            i = j + 1
            continue
        out.append(c)
        i += 1
    return "".join(out)


def functions(text):
    """(lines, first line, header) of each outermost function body."""
    found, depth, header_start, line, current = [], 0, 0, 1, None
    for i, c in enumerate(text):
        if c == "\n":
            line += 1
        elif c == "{":
            header = " ".join(text[header_start:i].split())
            if current is None and ")" in header and not CONTROL.match(header) and not header.endswith("="):
                current = (depth, line, header[-90:])
            depth += 1
            header_start = i + 1
        elif c == "}":
            depth -= 1
            header_start = i + 1
            if current is not None and depth == current[0]:
                found.append((line - current[1] + 1, current[1], current[2]))
                current = None
        elif c == ";":
            header_start = i + 1
    return found


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    problems, largest_file, largest_fn = [], (0, ""), (0, "")
    for area in AREAS:
        for dirpath, _, files in os.walk(os.path.join(root, area)):
            for name in sorted(files):
                if not name.endswith((".cpp", ".hpp", ".hxx", ".h")):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, root)
                with open(path, encoding="utf-8", errors="replace") as f:
                    src = f.read()
                n_lines = src.count("\n")
                largest_file = max(largest_file, (n_lines, rel))
                if n_lines > MAX_FILE_LINES:
                    problems.append(f"{rel}: {n_lines} lines (limit {MAX_FILE_LINES})")
                for n, first, header in functions(strip_comments_and_strings(src)):
                    largest_fn = max(largest_fn, (n, f"{rel}:{first}"))
                    if n > MAX_FUNCTION_LINES:
                        problems.append(f"{rel}:{first}: function of {n} lines (limit {MAX_FUNCTION_LINES}): {header}")
    print(f"largest file: {largest_file[1]} ({largest_file[0]} lines); "
          f"largest function: {largest_fn[1]} ({largest_fn[0]} lines)")
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
