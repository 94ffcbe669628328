#!/usr/bin/env python3
"""Fails on C++ functions longer than a threshold: the project keeps functions short (about 80
lines at most). A function's length is the lines of its body, from the line of its '{' to the
line of its '}' (what clang-tidy's readability-function-size counts as LineThreshold); lambdas
and local classes count towards the function around them.

  python3 scripts/check_function_size.py [--max=80] [--self-test] DIR_OR_FILE...

Lists each function over the threshold (file:line: name: N lines) and exits 1 when there is one.
It parses with a brace matcher (comments, strings, raw strings and preprocessor lines blanked),
not a compiler: fast (the whole of engine/ and server/ in about a second) and needs nothing
beyond Python. --self-test first checks the matcher on samples (ctest runs it so: tests/CMakeLists.txt).
"""
import re, sys, os

def strip(text):
    """Blanks comments, string/char literals and preprocessor lines, keeping newlines."""
    out, i, n = [], 0, len(text)
    at_line_start = True
    while i < n:
        c = text[i]
        if at_line_start:
            j = i
            while j < n and text[j] in ' \t': j += 1
            if j < n and text[j] == '#':
                # preprocessor line (with continuations)
                while j < n and text[j] != '\n':
                    if text[j] == '\\' and j + 1 < n and text[j + 1] == '\n':
                        out.append('\n'); j += 2; continue
                    j += 1
                i = j
                continue
        at_line_start = False
        if text.startswith('//', i):
            while i < n and text[i] != '\n': i += 1
            continue
        if text.startswith('/*', i):
            j = text.find('*/', i + 2); j = n if j < 0 else j + 2
            out.append('\n' * text.count('\n', i, j)); i = j; continue
        m = re.match(r'(?:u8|u|U|L)?R"([^(\s]*)\(', text[i:i+20]) if c in 'uULR' else None
        if m and (i == 0 or not (text[i-1].isalnum() or text[i-1] == '_')):
            end = text.find(')' + m.group(1) + '"', i + m.end())
            end = n if end < 0 else end + len(m.group(1)) + 2
            out.append('""' + '\n' * text.count('\n', i, end)); i = end; continue
        if c == '"' or (c == "'" and not (i > 0 and text[i-1].isalnum())):
            j = i + 1
            while j < n and text[j] != c:
                if text[j] == '\\': j += 1
                if j < n and text[j] == '\n': break
                j += 1
            out.append(c + c); i = j + 1; continue
        if c == '\n': at_line_start = True
        out.append(c); i += 1
    return ''.join(out)

CONTROL = re.compile(r'\b(if|for|while|switch|catch|do|else|try)\s*$')
CONTAINER = re.compile(r'\b(namespace|class|struct|union|enum)\b[^()]*$|extern\s*""\s*$')

def functions(text):
    s = strip(text)
    line_of = []
    ln = 1
    for ch in s:
        line_of.append(ln)
        if ch == '\n': ln += 1
    results = []
    def match_brace(i):
        depth = 0
        for j in range(i, len(s)):
            if s[j] == '{': depth += 1
            elif s[j] == '}':
                depth -= 1
                if depth == 0: return j
        return len(s) - 1
    def scan(start, end, scope):
        head_start = start
        i = start
        paren = 0
        while i < end:
            c = s[i]
            if c in '([': paren += 1
            elif c in ')]': paren -= 1
            elif c == ';' and paren == 0: head_start = i + 1
            elif c == '}' : head_start = i + 1
            elif c == '{' and paren == 0:
                head = s[head_start:i]
                close = match_brace(i)
                h = ' '.join(head.split())
                if CONTAINER.search(h) and '(' not in h.split('{')[0].split('=')[0] or re.search(r'\b(namespace|class|struct|union)\b', h) and '(' not in h:
                    scan(i + 1, close, h)
                    head_start = close + 1
                    i = close + 1
                    continue
                # member initializer braces inside a constructor's init list: x_{...}
                if re.search(r'\)\s*(const|noexcept|override|final|mutable|\s)*(->[^{=]*)?$', h) or re.search(r'\)\s*:.*[)}]\s*$', h):
                    if '=' in re.sub(r'operator\s*[^\s(]*', '', h.split('(')[0]) or CONTROL.search(h.split('(')[0]):
                        pass  # an initializer or a statement
                    else:
                        name = re.findall(r'([~\w:<>]+)\s*\(', h)
                        name = name[0] if name else h[:40]
                        results.append((line_of[i], line_of[close] - line_of[i], name))
                        head_start = close + 1
                        i = close + 1
                        continue
                # ctor init list member brace or initializer: skip group but keep head
                if re.search(r'\)\s*:', h) and re.search(r'[\w>]\s*$', h):
                    i = close + 1
                    continue
                head_start = close + 1
                i = close + 1
                continue
            i += 1
    scan(0, len(s), '')
    return results

SAMPLES = [
    # (source, [(name, body lines)])
    ('int f(int a) {\n  return a;\n}\n', [('f', 2)]),
    ('namespace n {\nstruct S {\n  S() : a_(1), b_{2} {\n    c();\n\n  }\n  int g() const { return 1; }\n};\n}\n',
     [('S', 3), ('g', 0)]),
    ('void h() {\n  auto l = [](int x) {\n    return x;\n  };\n  if (x) {\n  }\n  const char* s = "}{";\n}\n', [('h', 7)]),
    ('// void no() {\n/* void no2() { */\n#define M(x) { x }\nconst int table[] = {1, 2};\nvoid k() {\n}\n', [('k', 1)]),
    ('auto r = R"x(void no() { )x";\nstd::string q() { return "{"; }\nclass C : public B {\n void m() override {\n }\n};\n',
     [('q', 0), ('m', 1)]),
]


def self_test():
    ok = True
    for source, expected in SAMPLES:
        got = [(name.split('::')[-1], length) for _, length, name in functions(source)]
        if got != expected:
            print(f'self-test: {source!r}: found {got}, expected {expected}')
            ok = False
    return ok


def main():
    args = sys.argv[1:]
    threshold = 80
    if args and args[0].startswith('--max='):
        threshold = int(args[0][6:]); args = args[1:]
    if args and args[0] == '--self-test':
        args = args[1:]
        if not self_test(): return 2
    files = []
    for a in args:
        if os.path.isdir(a):
            for root, _, names in os.walk(a):
                files += [os.path.join(root, f) for f in names if f.endswith(('.cpp', '.hpp', '.h', '.cc'))]
        else:
            files.append(a)
    bad = []
    for f in sorted(files):
        with open(f, encoding='utf-8') as fh:
            for line, length, name in functions(fh.read()):
                if length > threshold: bad.append((f, line, length, name))
    for f, line, length, name in sorted(bad, key=lambda b: -b[2]):
        print(f'{f}:{line}: {name}: {length} lines (> {threshold})')
    return 1 if bad else 0

if __name__ == '__main__':
    sys.exit(main())
