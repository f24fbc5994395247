#!/usr/bin/env python3
"""The house rules that an include or a link can break, checked on the source tree.

  house_check.py SOURCE_DIR

Every quoted include names its owner (ff/firmware/..., ff/sim/..., ff/hal/..., ff/tools/...), so
who may use whom is a question of prefixes:
  - firmware/ includes no simulator and no tool header: it is the core;
  - sim/ includes no firmware header: the plant and the controller check each other;
  - hal/ includes no firmware, simulator or tool header, and no hal/ target links ff_firmware;
  - nothing outside tests/ includes a header under tests/ (product code does not depend on tests).
Prints each violation as FILE:LINE: the include, and exits 1 if there is any.
"""
import pathlib, re, sys

root = pathlib.Path(sys.argv[1]).resolve()
include = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
forbidden = {
    'firmware': ('ff/sim/', 'ff/tools/'),
    'sim': ('ff/firmware/',),
    'hal': ('ff/firmware/', 'ff/sim/', 'ff/tools/'),
}
sources = [p for p in root.rglob('*') if p.suffix in ('.cpp', '.hpp', '.ipp', '.h')
           and not p.relative_to(root).parts[0].startswith(('build', '.'))]
violations = []
for path in sources:
    rel = path.relative_to(root)
    top = rel.parts[0]
    text = path.read_text(errors='replace')
    for m in include.finditer(text):
        inc, line = m.group(1), text.count('\n', 0, m.start()) + 1
        if any(inc.startswith(p) for p in forbidden.get(top, ())):
            violations.append(f'{rel}:{line}: {top}/ includes "{inc}"')
        if top != 'tests' and ('tests/' in inc or inc.startswith('../')):
            target = (path.parent / inc).resolve()
            if inc.startswith('tests/') or root / 'tests' in target.parents:
                violations.append(f'{rel}:{line}: product code includes "{inc}" from tests/')
for cmake in (root / 'hal').rglob('CMakeLists.txt'):
    text = cmake.read_text()
    for m in re.finditer(r'target_link_libraries\([^)]*\bff_firmware\b[^)]*\)', text, re.S):
        line = text.count('\n', 0, m.start()) + 1
        violations.append(f'{cmake.relative_to(root)}:{line}: a hal/ target links ff_firmware')
for v in violations:
    print(v)
print(f'house_check: {len(sources)} sources, {len(violations)} violations')
sys.exit(1 if violations else 0)
