"""Sections that benchmark scripts write into docs/benchmarks.md besides report.py's own."""


def insert_section(doc_path, head, text, before=("## How long each stage took",)):
    """Puts `text` into the file at `doc_path` in place of the section starting with `head`, if there
    is one, else before the first of the sections `before` that the file has (or at the end)."""
    with open(doc_path) as f:
        doc = f.read()
    if head in doc:
        start = doc.index(head)
        end = doc.index("\n## ", start + 1) + 1 if "\n## " in doc[start + 1:] else len(doc)
        doc = doc[:start] + doc[end:]
    at = next((doc.index(b) for b in before if b in doc), len(doc))
    doc = doc[:at] + text + "\n" + doc[at:]
    with open(doc_path, "w") as f:
        f.write(doc)
