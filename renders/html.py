"""An offline HTML page beside a run's outputs: its videos, figures, tables and the command that made
each, opened from the folder with no server and no network (relative paths only).

    write_index(out_dir, "walk", [{"heading": "Video", "videos": ["walk.webm"], "command": "dogevo show walk"}])

A section is a dict with any of ``heading``, ``text``, ``videos`` and ``images`` (paths relative to
the folder), ``table`` ({"columns": [...], "rows": [[...], ...]}) and ``command``. The page checks
itself when it loads: every video's duration and first frame, every image's pixels, into a hidden
``<pre id="selfcheck">`` as JSON (tests/renders/test_html.py opens it in headless Chromium).
"""

from __future__ import annotations

import html
import os

STYLE = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.5em}h2{font-size:1.15em;margin-top:2em}video,img{max-width:100%;display:block;margin:.5em 0}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left}
code{background:#f3f3f3;padding:.1em .3em}"""

SELFCHECK = """<pre id="selfcheck" hidden></pre>
<script>
window.addEventListener("load", async () => {
  const videos = [...document.querySelectorAll("video")];
  await Promise.all(videos.map(v => new Promise(done => {
    if (v.readyState >= 2) return done();
    v.addEventListener("loadeddata", done); v.addEventListener("error", done); setTimeout(done, 15000);
  })));
  const report = {
    images: [...document.images].map(i => ({src: i.getAttribute("src"), ok: i.complete && i.naturalWidth > 0})),
    videos: videos.map(v => ({src: v.getAttribute("src"), duration: v.duration, ready: v.readyState,
                              width: v.videoWidth, height: v.videoHeight, error: v.error ? v.error.code : 0})),
  };
  document.getElementById("selfcheck").textContent = JSON.stringify(report);
});
</script>"""


def _section(s: dict) -> str:
    out = []
    if s.get("heading"):
        out.append(f"<h2>{html.escape(s['heading'])}</h2>")
    if s.get("text"):
        out.append(f"<p>{html.escape(s['text'])}</p>")
    for v in s.get("videos", ()):
        kind = {".webm": "video/webm", ".mp4": "video/mp4"}.get(os.path.splitext(v)[1].lower(), "")
        out.append(f'<video controls preload="auto" muted><source src="{html.escape(v)}" type="{kind}">'
                   f'<a href="{html.escape(v)}">{html.escape(v)}</a></video>')
    for im in s.get("images", ()):
        out.append(f'<a href="{html.escape(im)}"><img src="{html.escape(im)}" alt="{html.escape(im)}"></a>')
    t = s.get("table")
    if t:
        head = "".join(f"<th>{html.escape(str(c))}</th>" for c in t["columns"])
        rows = "".join("<tr>" + "".join(f"<td>{html.escape(str(x))}</td>" for x in r) + "</tr>" for r in t["rows"])
        out.append(f"<table><tr>{head}</tr>{rows}</table>")
    if s.get("command"):
        out.append(f"<p>Made by <code>{html.escape(s['command'])}</code></p>")
    return "\n".join(out)


def write_index(out_dir: str, title: str, sections, intro: str = "") -> str:
    """Write ``out_dir/index.html`` (atomically); returns its path. Paths in sections are relative
    to ``out_dir`` and must not leave it."""
    for s in sections:
        for p in list(s.get("videos", ())) + list(s.get("images", ())):
            if os.path.isabs(p) or p.startswith(".."):
                raise ValueError(f"write_index: {p} is not a path inside {out_dir}")
    body = "\n".join(_section(s) for s in sections)
    page = (f"<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{STYLE}</style></head>\n<body>\n<h1>{html.escape(title)}</h1>\n"
            + (f"<p>{html.escape(intro)}</p>\n" if intro else "") + body + "\n" + SELFCHECK + "\n</body></html>\n")
    path = os.path.join(out_dir, "index.html")
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(page)
    os.replace(tmp, path)
    return path
