"""The report as a static HTML page and as Markdown, from the report's data (report.json)."""
from __future__ import annotations

import html

from ..outputs import replacing

STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 72em; color: #222; }
table.check { border-collapse: collapse; margin: 0.6em 0 1.6em; font-size: 0.85em; }
table.check th, table.check td { border: 1px solid #bbb; padding: 2px 6px; text-align: right; }
table.check td.item { text-align: left; }
td.PASS { background: #dff3df; } td.KNOWN { background: #fff1c7; } td.FAIL { background: #f8d0d0; }
.summary { font-size: 1.1em; padding: 0.5em; background: #eef; border: 1px solid #99c; }
figure { display: inline-block; margin: 0.5em; } figure img { max-width: 34em; border: 1px solid #ccc; }
caption { text-align: left; font-weight: bold; padding: 0.3em 0; }
"""


def _fmt(v, digits: int = 5) -> str:
    if v is None:
        return "-"
    return f"{v:.{digits}g}"


def _cell_texts(cell) -> tuple[str, str, str, str]:
    return _fmt(cell["value"]), _fmt(cell["difference"], 3), _fmt(cell["tol"], 2), cell["status"]


def _meta_lines(meta: dict) -> list[str]:
    m = meta["machine"]
    sw = ", ".join(f"{k} {v}" for k, v in meta["software"].items() if v)
    return [f"slom_mj {meta['version']} ({sw}); engines: {', '.join(meta['engines'])}; "
            f"basin resolution {meta['resolution']:g} m on "
            + (f"the Dask scheduler {meta['scheduler']}" if meta.get("scheduler") else f"{meta['workers']} workers")
            + ("; quick mode" if meta["quick"] else ""),
            f"machine: {m['platform']}, {m['cpus']} CPUs, {m['processor']}, Python {m['python']}; "
            f"wall time {meta['wall_s']:.1f} s"
            + (" (" + ", ".join(f"{k} {v:.1f} s" for k, v in meta["stages_s"].items()) + ")"
               if meta.get("stages_s") else ""),
            *([] if not meta.get("basin_cost") else [
                "basin runs made now: " + "; ".join(_cost_text(e, c) for e, c in meta["basin_cost"].items())]),
            "parameters: " + ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
                                       for k, v in meta["params"].items())]


def _cost_text(engine: str, c: dict) -> str:
    per_hop = f" ({1e3 * c['worker_s'] / c['hops']:.2f} ms a hop)" if c["hops"] else ""
    reused = f", and {c['reused']} read from the store" if c.get("reused") else ""
    return f"{engine}: {c['runs']} runs, {c['hops']} hops, {c['worker_s']:.0f} worker-seconds{per_hop}{reused}"


def _where(group: dict) -> str:
    """An unexplained group's failing rows, each with where it fails: "lqr, UAN (converge:
    reference, mujoco; no-saturation: mujoco)"."""
    def one(pairs) -> str:
        by: dict[str, list[str]] = {}
        for engine, criterion in pairs:
            by.setdefault(criterion, []).append(engine)
        return "; ".join(f"{c}: {', '.join(es)}" if c else ", ".join(es) for c, es in by.items())
    where = group.get("where", {})
    return "; ".join(f"{r} ({one(where[r])})" if r in where else r for r in group["rows"])


def summary_text(summary: dict) -> str:
    return "; ".join(f"{col}: {c['PASS']} PASS, {c['KNOWN']} KNOWN, {c['FAIL']} FAIL" for col, c in summary.items())


def write_html(report: dict, path: str) -> None:
    e = html.escape
    meta = report["meta"]
    out = ["<!DOCTYPE html>", "<html lang='en'><head><meta charset='utf-8'>",
           "<title>slom_mj: the thesis reproduced</title>", f"<style>{STYLE}</style></head><body>",
           "<h1>slom_mj: the thesis reproduced</h1>",
           f"<p class='summary' id='summary'>{e(summary_text(report['summary']))}</p>"]
    out += [f"<p class='meta'>{e(line)}</p>" for line in _meta_lines(meta)]
    out.append("<p>Status: PASS within the tolerance; KNOWN out of it for a documented reason "
               "(linked); FAIL otherwise.  Tolerances: slom_mj/tolerances.py.</p>")
    out.append("<ul>" + "".join(f"<li><a href='#{s['anchor']}'>{e(s['title'])}</a></li>"
                                for s in report["sections"]) + "<li><a href='#known'>Known differences</a></li></ul>")
    if meta.get("render"):
        out.append(f"<figure><img src='{e(meta['render'])}' alt='a rendered frame'>"
                   f"<figcaption>{e(meta['render_caption'])}</figcaption></figure>")
    else:
        out.append(f"<p>{e(meta['render_caption'])}</p>")
    for s in report["sections"]:
        out.append(f"<h2 id='{s['anchor']}'>{e(s['title'])}</h2>")
        if s["text"]:
            out.append(f"<p>{e(s['text'])}</p>")
        for t in s["tables"]:
            cols = t["columns"]
            out.append("<table class='check'>")
            out.append(f"<caption>{e(t['caption'])}</caption>")
            out.append("<tr><th rowspan='2'>item</th><th rowspan='2'>thesis</th>"
                       + "".join(f"<th colspan='4'>{e(c)}</th>" for c in cols) + "</tr>")
            out.append("<tr>" + "<th>value</th><th>difference</th><th>tol</th><th>status</th>" * len(cols) + "</tr>")
            for r in t["rows"]:
                tds = [f"<td class='item'>{e(r['item'])}</td><td>{_fmt(r['thesis'])}</td>"]
                for c in cols:
                    cell = r["cells"].get(c)
                    if cell is None:
                        tds.append("<td></td>" * 4)
                        continue
                    v, d, tol, st = _cell_texts(cell)
                    status = st if cell["known"] is None else \
                        f"<a href='#known-{cell['known']}' title='{e(report['known'][cell['known']]['line'])}'>{st}</a>"
                    tds.append(f"<td>{v}</td><td>{d}</td><td>{tol}</td><td class='{st}'>{status}</td>")
                out.append(f"<tr class='row'>{''.join(tds)}</tr>")
            out.append("</table>")
        for path_, caption in s["figures"]:
            out.append(f"<figure><img src='{e(path_)}' alt='{e(caption)}'><figcaption>{e(caption)}</figcaption></figure>")
    out.append("<h2 id='known'>Known differences</h2>")
    for key, k in report["known"].items():
        out.append(f"<h3 id='known-{key}'>{e(k['title'])}</h3><p><b>{e(k['line'])}.</b> {e(k['text'])}</p>")
    for key, o in report.get("open", {}).items():
        out.append(f"<h3 id='open-{key}'>Not explained (FAIL): {e(o['title'])}</h3>"
                   f"<p><b>FAIL rows here: {e(_where(o))}.</b> {e(o['text'])}</p>")
    out.append("</body></html>")
    with replacing(path) as fh:
        fh.write("\n".join(out))


def write_markdown(report: dict, path: str) -> None:
    meta = report["meta"]
    out = ["# slom_mj: the thesis reproduced", "", f"**{summary_text(report['summary'])}**", ""]
    out += [line + "  " for line in _meta_lines(meta)] + [""]
    out.append("Status: PASS within the tolerance; KNOWN out of it for a documented reason; FAIL otherwise.")
    out.append("")
    if meta.get("render"):
        out += [f"![{meta['render_caption']}]({meta['render']})", ""]
    for s in report["sections"]:
        out += [f"## {s['title']}", ""] + ([s["text"], ""] if s["text"] else [])
        for t in s["tables"]:
            cols = t["columns"]
            out += [f"**{t['caption']}**", ""]
            out.append("| item | thesis | " + " | ".join(f"{c} value | difference | tol | status" for c in cols) + " |")
            out.append("|---" * (2 + 4 * len(cols)) + "|")
            for r in t["rows"]:
                cells = []
                for c in cols:
                    cell = r["cells"].get(c)
                    if cell is None:
                        cells += [""] * 4
                        continue
                    v, d, tol, st = _cell_texts(cell)
                    cells += [v, d, tol, st if cell["known"] is None else f"[{st}](#{cell['known']})"]
                out.append(f"| {r['item']} | {_fmt(r['thesis'])} | " + " | ".join(cells) + " |")
            out.append("")
        for path_, caption in s["figures"]:
            out += [f"![{caption}]({path_})", ""]
    out += ["## Known differences", ""]
    for key, k in report["known"].items():
        out += [f"### {k['title']}", f'<a id="{key}"></a>', "", f"**{k['line']}.** {k['text']}", ""]
    for key, o in report.get("open", {}).items():
        out += [f"### Not explained (FAIL): {o['title']}", f'<a id="open-{key}"></a>', "",
                f"**FAIL rows here: {_where(o)}.** {o['text']}", ""]
    with replacing(path) as fh:
        fh.write("\n".join(out))
