"""Regenerate docs/api and the API nav of mkdocs.yml: python tools/gen_api_pages.py"""

import importlib
import pathlib
import pkgutil

root = pathlib.Path("docs/api")
nav = ["  - API reference:"]
for pkg in ("microrobot_env", "sdpd", "microrobot_files"):
    mod = importlib.import_module(pkg)
    names = [pkg]
    for m in pkgutil.walk_packages(mod.__path__, pkg + "."):
        names.append(m.name)
    d = root / pkg
    for old in d.glob("*.md"):
        old.unlink()
    d.mkdir(parents=True, exist_ok=True)
    nav.append(f"      - {pkg}:")
    for name in names:
        short = name.split(".", 1)[1] if "." in name else "index"
        (d / f"{short}.md").write_text(f"# {name}\n\n::: {name}\n")
        nav.append(f"          - {name if short == 'index' else short}: api/{pkg}/{short}.md")
y = pathlib.Path("mkdocs.yml").read_text()
i = y.index("  - API reference:")
j = y.index("  - Development:", i)
pathlib.Path("mkdocs.yml").write_text(y[:i] + "\n".join(nav) + "\n" + y[j:])
