"""Text rendering of ``graspkit forces`` and ``graspkit quality`` (from their JSON dictionaries)."""

from __future__ import annotations


def _f(x, fmt: str = ".4g") -> str:
    return "—" if x is None else format(x, fmt)


def _vec(v, fmt: str = ".4g") -> str:
    return "—" if v is None else "[" + ", ".join(format(x, fmt) for x in v) + "]"


def _contacts_table(contacts) -> list[str]:
    lines = [f"    {'contact':10s} {'f_n [N]':>9s} {'|f_t| [N]':>9s} {'margin [N]':>10s} {'angle [deg]':>11s}  f"]
    for c in contacts:
        lines.append(f"    {c['name']:10s} {_f(c['f_n']):>9s} {_f(c['f_t']):>9s} {_f(c['margin']):>10s} "
                     f"{_f(c['angle_margin_deg'], '.3g'):>11s}  {_vec(c['f'])}"
                     + ("  (bilateral)" if c.get("bilateral") else ""))
    return lines


def _certificate(cert) -> str:
    if not cert:
        return ""
    w = ", ".join(f"{n} {cert['weights'][n]:.2g}" for n in cert["contacts"])
    kinds = "; ".join(f"{n}: {', '.join(cert['constraints'].get(n, []))}" for n in cert["contacts"])
    return f"    certificate (Clarabel): contact {cert['contact']} cannot be satisfied; weights {w} ({kinds})"


def forces_text(d: dict) -> str:
    """The text report of ``graspkit forces``."""
    cmd = d["command"]
    out = [f"Forces under friction: {d.get('name') or d.get('config')}",
           f"  command: {cmd}; mu: {_vec(d['mu'], '.3g')}; fmin: {_f(d['fmin'])} N; fmax: {_f(d['fmax'])} N; "
           f"disturbance vertices: {d['n_disturbance_vertices']}"
           + ("; world-fixed load (load stiffness included)" if d.get("world_fixed_load") else "")]
    a = d["at_command"]
    out += ["", f"At the command {cmd} = {_vec(a['sigma_r'])}: {'feasible' if a['feasible'] else 'NOT feasible'}, "
            f"smallest margin {_f(a['margin'])} N", *_contacts_table(a["contacts"])]
    o = d["optimal"]
    out += ["", f"Optimal command (maximise the smallest margin): {o['status']}"]
    if o["status"] == "optimal":
        out.append(f"    {cmd} = {_vec(o['sigma_r'])}: margin {_f(o['margin'])} N, "
                   f"{'feasible' if o['feasible'] else 'NOT feasible'}; barrier cost (SGVcost) {_f(o['barrier_cost'])}; "
                   f"solve {1e3 * o['solve_time_s']:.3g} ms")
        out += _contacts_table(o["contacts"])
    if o.get("note"):
        out.append(f"    note: {o['note']}")
    if o.get("certificate"):
        out.append(_certificate(o["certificate"]))
    m = d["mu_star"]
    out += ["", "Smallest common friction coefficient mu*: "
            + (f"{m['value']:.6g}" if m["value"] is not None else "none (no mu suffices)")
            + (" (scale-free: no load and no fixed preload; over all reachable forces with f_n > 0)"
               if m["scale_free"] else "")]
    if m.get("unloaded_contacts"):
        out.append(f"    note: at that command {', '.join(m['unloaded_contacts'])} carry no normal force "
                   "(give fmin to require a squeeze)")
    if m.get("certificate"):
        out.append(_certificate(m["certificate"]))
    out += ["", "Largest disturbance along each direction (d * direction resisted) [x direction]:",
            f"    {'direction':10s} {'fixed command':>14s} {'re-optimised':>14s}"]
    for r in d["max_disturbance"]:
        fx = _f(r["fixed_command"]) if r["fixed_status"] == "optimal" else r["fixed_status"]
        ro = _f(r["reoptimised"]) if r["reoptimised_status"] == "optimal" else r["reoptimised_status"]
        out.append(f"    {r['label'] or _vec(r['direction']):10s} {fx:>14s} {ro:>14s}")
    return "\n".join(out) + "\n"


def quality_text(d: dict) -> str:
    """The text report of ``graspkit quality``."""
    s = d["syngrasp"]
    out = [f"Grasp quality: {d.get('name') or d.get('config')}", "",
           "SynGrasp's indices (blind to synergies and units):",
           f"    sigma_min(G) {s['sigma_min_G']:.4g}; isotropy sigma_min/sigma_max(G) {s['isotropy_G']:.4g}",
           f"    distance from singular configurations sigma_min(H_O) {s['distance_singular']:.4g}; "
           f"uniformity sigma_max/sigma_min(H_O) {s['uniformity']:.4g}; ellipsoid volume {s['ellipsoid_volume']:.4g}"]
    fc = d.get("ferrari_canny")
    if fc:
        out += ["", f"Ferrari-Canny epsilon ({fc['edges']}-edge pyramids, torques / L = {fc['length']:.4g} m): "
                f"L1 {fc['l1']:.4g}, Linf {fc['linf']:.4g}"]
    sa = d.get("synergy_aware")
    if sa:
        out += ["", "Synergy-aware indices:",
                f"    singular values of R_u (object motion per unit command): {_vec(sa['singular_values_R_u'])}",
                f"    singular values of R_f (contact force per unit command): {_vec(sa['singular_values_R_f'])}",
                f"    controllable internal forces: dim {sa['internal_forces_dim']} "
                f"(rank margin x{_f(sa['internal_forces_margin'], '.3g')})",
                f"    mu*: {_f(sa['mu_star'], '.6g')}; best margin: {_f(sa['best_margin'])} N ({sa['best_margin_status']})",
                f"    disturbance radius (re-optimised, ± axes): {_f(sa['disturbance_radius'])} N"
                + (f", worst {sa['disturbance_worst_direction']}" if sa.get("disturbance_worst_direction") else "")]
    st = d.get("stability")
    if st:
        out += ["", f"Stiffness eigenvalues (symmetric part, SI): {_vec(st['eigenvalues'])}; "
                f"{'stable' if st['stable'] else 'NOT positive definite: unstable along ' + st['direction_label']}"]
    for n in d.get("notes", []):
        out.append(f"note: {n}")
    return "\n".join(out) + "\n"
