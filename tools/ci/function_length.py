#!/usr/bin/env python3
"""Functions over the length limit, against the list of the ones that have a reason to be long.

  function_length.py SOURCE_DIR [--limit 60] [--list]

Scans the C++ sources of firmware/, hal/, sim/ and tools/ (tests are left out: a test reads as one
scenario from top to bottom). A function is an outermost brace block whose head has a parameter
list and is not a namespace, type or control statement; lambdas inside count toward the function
that holds them. Each function over the limit must appear in tools/ci/long_functions.txt as
"PATH NAME  reason" (its reason is what the line says after the name); one that is not listed, or a
listed one that is gone or no longer long, is an error. --list prints every function over the limit.
"""
import argparse, pathlib, re, sys

SCOPE = ('firmware', 'hal', 'sim', 'tools')
HEAD_SKIP = re.compile(r'^(namespace|class|struct|enum|union|extern)\b')
CONTROL = re.compile(r'\b(if|for|while|switch|catch)\s*\(.*\)$')


def strip(text):
    """Comments, string and character literals blanked, line breaks kept."""
    text = re.sub(r'//[^\n]*', '', text)
    text = re.sub(r'/\*.*?\*/', lambda m: '\n' * m.group(0).count('\n'), text, flags=re.S)
    text = re.sub(r'R"(\w*)\((.*?)\)\1"', lambda m: '""' + '\n' * m.group(0).count('\n'), text, flags=re.S)
    text = re.sub(r'"(\\.|[^"\\\n])*"', '""', text)
    text = re.sub(r"'(\\.|[^'\\\n])*'", "''", text)
    text = re.sub(r'^[ \t]*#[^\n]*', '', text, flags=re.M)
    return text


def functions(text):
    """(name, first line, length in lines) of each outermost function body."""
    text = strip(text)
    depth, fn_depth, last, start, name = 0, None, 0, 0, ''
    for i, c in enumerate(text):
        if c == '{':
            if fn_depth is None:
                head = ' '.join(text[last:i].split())
                if ('(' in head and not HEAD_SKIP.match(head) and not CONTROL.search(head)
                        and not head.endswith('=')):
                    m = re.search(r'(operator\s*\S+?|[~\w:]+)\s*(<[^()]*>)?\s*\(', head)
                    name = m.group(1) if m else head[:40]
                    fn_depth, start = depth, text.count('\n', 0, i) + 1
            depth += 1
            last = i + 1
        elif c == '}':
            depth -= 1
            last = i + 1
            if fn_depth is not None and depth == fn_depth:
                yield name, start, text.count('\n', 0, i) + 1 - start + 1
                fn_depth = None
        elif c == ';':
            last = i + 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('root')
    ap.add_argument('--limit', type=int, default=60)
    ap.add_argument('--list', action='store_true')
    a = ap.parse_args()
    root = pathlib.Path(a.root).resolve()
    allow_file = root / 'tools/ci/long_functions.txt'
    allowed = {}
    for n, line in enumerate(allow_file.read_text().splitlines(), 1):
        if not line.strip() or line.startswith('#'):
            continue
        parts = line.split(None, 2)
        if len(parts) < 3:
            print(f'{allow_file.relative_to(root)}:{n}: "{line}" has no reason (PATH NAME reason)')
            return 1
        allowed[(parts[0], parts[1])] = parts[2]
    long_ones = []
    for top in SCOPE:
        for path in sorted((root / top).rglob('*')):
            if path.suffix not in ('.cpp', '.hpp', '.ipp'):
                continue
            rel = str(path.relative_to(root))
            for name, start, length in functions(path.read_text(errors='replace')):
                if length > a.limit:
                    long_ones.append((rel, name, start, length))
    errors = 0
    seen = set()
    for rel, name, start, length in sorted(long_ones, key=lambda x: -x[3]):
        key = (rel, name)
        seen.add(key)
        if a.list:
            print(f'{length:4d} {rel}:{start} {name}  {allowed.get(key, "(no reason)")}')
        if key not in allowed:
            print(f'{rel}:{start}: {name} is {length} lines (limit {a.limit}) and has no reason in '
                  f'tools/ci/long_functions.txt: split it, or say there why it is one function')
            errors += 1
    for key in sorted(set(allowed) - seen):
        print(f'tools/ci/long_functions.txt: {key[0]} {key[1]} is not over {a.limit} lines any more: '
              f'remove its line')
        errors += 1
    print(f'function_length: {len(long_ones)} functions over {a.limit} lines, {len(allowed)} with a '
          f'reason, {errors} errors')
    return 1 if errors else 0


if __name__ == '__main__':
    sys.exit(main())
