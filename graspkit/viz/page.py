"""The viewer pages: a small panel (mode selector + legend) over MeshCat, static or live.

Both pages carry the same panel: the grasp's name, a ``<select>`` of the modes (plus "scene only"
and, when there are several modes, "all, in sequence": the page shows each mode in turn, one
period each, the legend naming the one on screen), an "object" check box, and a legend of at most
four lines that names the mode on screen and its scale. Choosing a mode runs, in the browser, the MeshCat
commands that show it: one ``set_property visible`` per mode group and the mode's
``set_animation``, packed by Python exactly as MeshCat's own commands (msgpack, base64). The
fragment ``#mode=<name>`` (or ``#mode=none``) picks the mode on load.

* :func:`static_page`: MeshCat's standalone page (``Visualizer.static_html()``) with its drawing
  commands made synchronous (MeshCat issues them as ``fetch()`` promises, which the panel's
  initial selection could overtake) and the panel added.
* :func:`live_page`: the page the viewer server serves at ``/graspkit``: MeshCat's viewer
  connected to the server's websocket, with the same panel.
"""

from __future__ import annotations

import base64
import json
import re

__all__ = ["ModeEntry", "panel_html", "static_page", "live_page", "PANEL_ID", "LEGEND_ID", "SELECT_ID"]

PANEL_ID, LEGEND_ID, SELECT_ID = "graspkit-panel", "graspkit-legend", "graspkit-mode"


class ModeEntry:
    """One choice of the selector: ``name`` (``none``, ``all`` or a mode name), its option text,
    its legend lines and the packed MeshCat commands that show it."""

    def __init__(self, name: str, title: str, legend: list[str], commands: list[bytes]):
        self.name, self.title, self.legend, self.commands = name, title, list(legend), list(commands)

    def to_json(self) -> dict:
        return {"name": self.name, "title": self.title, "legend": self.legend,
                "cmds": [base64.b64encode(c).decode("ascii") for c in self.commands]}


_STYLE = (f"#{PANEL_ID}{{position:fixed;left:8px;top:8px;z-index:10;background:rgba(255,255,255,.9);"
          "font:12px sans-serif;padding:6px 8px;border-radius:4px;max-width:46em;line-height:1.35}"
          f"#{PANEL_ID} select{{font:12px sans-serif;max-width:40em}}"
          f"#{LEGEND_ID}{{white-space:pre-wrap;margin-top:4px}}")

_SCRIPT = """
(function () {
  var GK = %(data)s;
  function run(b64) {
    var s = atob(b64), a = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
    viewer.handle_command_bytearray(a);
  }
  var sel = document.getElementById("%(select)s"), legend = document.getElementById("%(legend)s");
  var byName = {}, timer = null;
  GK.entries.forEach(function (e) {
    byName[e.name] = e;
    var o = document.createElement("option");
    o.value = e.name; o.textContent = e.title; sel.appendChild(o);
  });
  function show(name, apply) {
    var e = byName[name] || byName[GK.initial];
    sel.value = e.name;
    legend.textContent = e.legend.join("\\n");
    if (timer) { clearInterval(timer); timer = null; }
    if (e.name === "all" && GK.sequence.length) {   // every mode in turn, the legend naming the one on screen
      var k = 0;
      var step = function () {
        var m = byName[GK.sequence[k]];
        m.cmds.forEach(run);
        var lines = m.legend.slice();
        lines[0] += " · all modes in sequence";
        legend.textContent = lines.join("\\n");
        k = (k + 1) %% GK.sequence.length;
      };
      step();
      timer = setInterval(step, 1000 * GK.seconds_per_mode);
      return;
    }
    if (apply) e.cmds.forEach(run);
  }
  sel.addEventListener("change", function () { show(sel.value, true); });
  Object.keys(GK.toggles).forEach(function (k) {      // show / hide parts of the scene (the object ...)
    var box = document.getElementById("graspkit-show-" + k);
    if (box) box.addEventListener("change", function () { GK.toggles[k][box.checked ? "on" : "off"].forEach(run); });
  });
  var hide = /[#&]hide=([^&]+)/.exec(location.hash);
  if (hide) decodeURIComponent(hide[1]).split(",").forEach(function (k) {
    var box = document.getElementById("graspkit-show-" + k);
    if (GK.toggles[k]) { GK.toggles[k].off.forEach(run); if (box) box.checked = false; }
  });
  var m = /[#&]mode=([^&]+)/.exec(location.hash);
  var first = m ? decodeURIComponent(m[1]) : GK.initial;
  show(first, GK.apply_initial || first !== GK.initial);
  window.graspkit = {show: function (n) { show(n, true); }, entries: GK.entries};
})();
"""


def panel_html(title: str, entries: list[ModeEntry], initial: str, *, seconds_per_mode: float,
               sequence: list[str], apply_initial: bool, toggles: dict | None = None) -> str:
    """The panel: a ``<div>`` (title, selector, check boxes of ``toggles``, legend) and its script.
    ``toggles``: ``{name: (commands that show it, commands that hide it)}`` (e.g. the object);
    the fragment ``#hide=object`` hides one on load."""
    toggles = toggles or {}
    enc = lambda cmds: [base64.b64encode(c).decode("ascii") for c in cmds]  # noqa: E731
    data = {"entries": [e.to_json() for e in entries], "initial": initial, "seconds_per_mode": seconds_per_mode,
            "sequence": sequence, "apply_initial": bool(apply_initial),
            "toggles": {k: {"on": enc(on), "off": enc(off)} for k, (on, off) in toggles.items()}}
    boxes = "".join(f' <label><input type="checkbox" id="graspkit-show-{k}" checked> {k}</label>' for k in toggles)
    first = next((e for e in entries if e.name == initial), entries[0])
    legend = _escape("\n".join(first.legend))        # the legend without scripts, too
    return (f"<style>{_STYLE}</style>\n"
            f'<div id="{PANEL_ID}"><b>graspkit</b>: {_escape(title)}<br>'
            f'<label>mode <select id="{SELECT_ID}"></select></label>{boxes}'
            f'<div id="{LEGEND_ID}">{legend}</div></div>\n'
            "<script>" + _SCRIPT % {"data": json.dumps(data).replace("</", "<\\/"), "select": SELECT_ID,
                                    "legend": LEGEND_ID} + "</script>\n")


_FETCH = re.compile(r'fetch\("(data:application/octet-binary;base64,[A-Za-z0-9+/=]+)"\)\s*'
                    r'\.then\(res => res\.arrayBuffer\(\)\)\s*'
                    r'\.then\(buffer => viewer\.handle_command_bytearray\(new Uint8Array\(buffer\)\)\);')

_RUN_SYNC = ("<script>function graspkit_run(u){var s=atob(u.slice(u.indexOf(',')+1)),a=new Uint8Array(s.length);"
             "for(var i=0;i<s.length;i++)a[i]=s.charCodeAt(i);viewer.handle_command_bytearray(a);}</script>")


def static_page(meshcat_html: str, panel: str) -> str:
    """MeshCat's standalone page with synchronous drawing commands and ``panel`` before ``</body>``."""
    html = _FETCH.sub(lambda m: f'graspkit_run("{m.group(1)}");', meshcat_html)
    html = html.replace("<body>", "<body>" + _RUN_SYNC, 1)
    return html.replace("</body>", panel + "</body>", 1)


def live_page(panel: str) -> str:
    """The page served at ``/graspkit``: MeshCat's viewer on the server's websocket, with ``panel``."""
    return ("<!DOCTYPE html>\n<html><head><meta charset=utf-8><title>graspkit viewer (MeshCat)</title>"
            "<style>body{margin:0}#meshcat-pane{width:100vw;height:100vh;overflow:hidden}</style></head><body>"
            '<div id="meshcat-pane"></div><script src="/static/main.min.js"></script>'
            '<script>var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));'
            'try { viewer.connect(); } catch (e) { console.info("no MeshCat websocket: ", e); }</script>\n'
            + panel + "</body></html>\n")


def _escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
