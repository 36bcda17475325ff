#!/usr/bin/env python3
"""Writes the small OpenDRIVE files the import tests read (run from this folder:
python3 generate.py). The files are committed; the tests do not run this."""
import math

HEADER = """<?xml version="1.0" encoding="UTF-8"?>
<OpenDRIVE>
  <header revMajor="1" revMinor="6" name="{name}" version="1" north="0" south="0" east="0" west="0"/>
"""


def lanes(left=1, right=1, width=3.5, sidewalk=3.0, width_b=0.0, offset=None, marks={}):
    """marks: laneChange of a lane's outer border by lane id (default both)."""
    out = ["    <lanes>"]
    if offset is not None:
        out.append(f'      <laneOffset s="0" a="{offset}" b="0" c="0" d="0"/>')
    out.append('      <laneSection s="0">')

    def side(tag, n, sign):
        rows = [f"        <{tag}>"]
        for i in range(1, n + 1):
            rows.append(f'          <lane id="{sign * i}" type="driving" level="false">'
                        f'<width sOffset="0" a="{width}" b="{width_b}" c="0" d="0"/>'
                        f'<roadMark sOffset="0" type="{"broken" if i < n else "solid"}" '
                        f'laneChange="{marks.get(sign * i, "both") if i < n else "none"}"/></lane>')
        if sidewalk and n:
            rows.append(f'          <lane id="{sign * (n + 1)}" type="sidewalk" level="false">'
                        f'<width sOffset="0" a="{sidewalk}" b="0" c="0" d="0"/></lane>')
        rows.append(f"        </{tag}>")
        return rows

    if left:
        out += side("left", left, 1)
    out.append('        <center><lane id="0" type="none" level="false"/></center>')
    if right:
        out += side("right", right, -1)
    out += ["      </laneSection>", "    </lanes>"]
    return "\n".join(out)


def road(rid, length, geoms, lanes_xml, junction="-1", pred=None, succ=None, signals=""):
    link = ""
    if pred or succ:
        link = "    <link>"
        for tag, l in (("predecessor", pred), ("successor", succ)):
            if l:
                extra = f' contactPoint="{l[2]}"' if l[0] == "road" else ""
                link += f'<{tag} elementType="{l[0]}" elementId="{l[1]}"{extra}/>'
        link += "</link>\n"
    g = "\n".join(f"      {x}" for x in geoms)
    return (f'  <road name="r{rid}" length="{length:.6f}" id="{rid}" junction="{junction}">\n'
            f"{link}"
            f'    <type s="0" type="town"><speed max="50" unit="km/h"/></type>\n'
            f"    <planView>\n{g}\n    </planView>\n"
            f"{lanes_xml}\n{signals}  </road>\n")


def geom(s, x, y, hdg, length, shape):
    return (f'<geometry s="{s:.6f}" x="{x:.6f}" y="{y:.6f}" hdg="{hdg:.9f}" '
            f'length="{length:.6f}">{shape}</geometry>')


def write(name, body):
    with open(name + ".xodr", "w") as f:
        f.write(HEADER.format(name=name) + body + "</OpenDRIVE>\n")


# Single roads: each geometry kind, a lane-width polynomial.
write("straight", road(1, 200, [geom(0, 0, 0, 0, 200, "<line/>")], lanes()))
write("arc", road(1, 150, [geom(0, 0, 0, 0, 150, '<arc curvature="0.01"/>')], lanes()))
# Line, clothoid 0 -> 1/40 over 60 m, arc, clothoid back, line.
k, ls = 1 / 40, 60.0
spiral = [geom(0, 0, 0, 0, 50, "<line/>")]
# The starts of the later records follow from the earlier ones (sampled here
# with a fine Euler sum; the importer checks the joins to 0.5 m).


def advance(x, y, h, k0, k1, L, n=20000):
    for i in range(n):
        t = (i + 0.5) * L / n
        hh = h + k0 * t + 0.5 * (k1 - k0) / L * t * t
        x += math.cos(hh) * L / n
        y += math.sin(hh) * L / n
    return x, y, h + k0 * L + 0.5 * (k1 - k0) * L


x, y, h, s = 50.0, 0.0, 0.0, 50.0
for k0, k1, L, shape in ((0, k, ls, f'<spiral curvStart="0" curvEnd="{k}"/>'),
                         (k, k, 40, f'<arc curvature="{k}"/>'),
                         (k, 0, ls, f'<spiral curvStart="{k}" curvEnd="0"/>'),
                         (0, 0, 50, "<line/>")):
    spiral.append(geom(s, x, y, h, L, shape))
    x, y, h = advance(x, y, h, k0, k1, L)
    s += L
write("spiral", road(1, s, spiral, lanes()))


def pp3_length(bu, cu, du, bv, cv, dv, n=20000):
    total = 0.0
    for i in range(n):
        p = (i + 0.5) / n
        total += math.hypot(bu + 2 * cu * p + 3 * du * p * p, bv + 2 * cv * p + 3 * dv * p * p) / n
    return total


# An S-bend as a normalised paramPoly3: u = 120 p, v = 30 p^2 (3 - 2 p).
L = pp3_length(120, 0, 0, 0, 90, -60)
write("parampoly3", road(1, L, [geom(0, 0, 0, 0.3, L,
      '<paramPoly3 aU="0" bU="120" cU="0" dU="0" aV="0" bV="0" cV="90" dV="-60" pRange="normalized"/>')],
      lanes()))
# poly3: v = 0.002 u^2 over u in [0, 100].
n = 20000
Lp = sum(math.hypot(1, 0.004 * (i + 0.5) * 100 / n) * 100 / n for i in range(n))
write("poly3", road(1, Lp, [geom(0, 0, 0, 0, Lp, '<poly3 a="0" b="0" c="0.002" d="0"/>')], lanes()))
# Lanes widening from 3.4 m to 3.6 m over 100 m, two each way, centre shifted 0.5 m left.
write("lane_width", road(1, 100, [geom(0, 0, 0, 0, 100, "<line/>")],
                         lanes(left=2, right=2, width=3.4, width_b=0.002, offset=0.5)))


def connector(cid, jid, p0, h0, p1, h1, pred, succ, W=3.5, lane_from=None, lane_to=None):
    """A connecting road from pose (p0, h0) to (p1, h1): a cubic Hermite
    curve as a normalised paramPoly3, one lane (-1) centred on it, linked to
    lane_from of the incoming road and lane_to of the outgoing one."""
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    c, s_ = math.cos(h0), math.sin(h0)
    u1, v1 = c * dx + s_ * dy, -s_ * dx + c * dy
    dh = h1 - h0
    chord = math.hypot(dx, dy)
    t0 = (chord, 0.0)
    t1 = (chord * math.cos(dh), chord * math.sin(dh))
    bu, bv = t0
    cu = 3 * u1 - 2 * t0[0] - t1[0]
    cv = 3 * v1 - 2 * t0[1] - t1[1]
    du = -2 * u1 + t0[0] + t1[0]
    dv = -2 * v1 + t0[1] + t1[1]
    L = pp3_length(bu, cu, du, bv, cv, dv)
    shape = (f'<paramPoly3 aU="0" bU="{bu:.6f}" cU="{cu:.6f}" dU="{du:.6f}" aV="0" '
             f'bV="{bv:.6f}" cV="{cv:.6f}" dV="{dv:.6f}" pRange="normalized"/>')
    lane_xml = lanes(left=0, right=1, sidewalk=0, offset=W / 2, width=W)
    if lane_from is not None:
        lane_xml = lane_xml.replace(
            '<lane id="-1" type="driving" level="false">',
            f'<lane id="-1" type="driving" level="false"><link><predecessor id="{lane_from}"/>'
            f'<successor id="{lane_to}"/></link>', 1)
    return road(cid, L, [geom(0, p0[0], p0[1], h0, L, shape)], lane_xml, junction=str(jid),
                pred=("road",) + pred, succ=("road",) + succ)


def junction_file(name, angles, signals, stops):
    """Arms start R m from the origin and run outward 100 m; a junction (id
    100) joins every pair of arms with a connecting road."""
    R, W = 12.0, 3.5
    body, conns = "", []
    arms = {}
    for i, a in enumerate(angles):
        rid = i + 1
        hdg = math.radians(a)
        x, y = R * math.cos(hdg), R * math.sin(hdg)
        arms[rid] = (x, y, hdg)
        sig = ""
        if rid in signals:
            sig = ('    <signals><signal s="3" t="4" id="%d" name="light" dynamic="yes" '
                   'orientation="-" country="OpenDRIVE" type="1000001" subtype="-1" '
                   'zOffset="2" height="1" width="0.5"/></signals>\n' % (10 + rid))
        if rid in stops:
            sig = ('    <signals><signal s="3" t="4" id="%d" name="stop" dynamic="no" '
                   'orientation="-" country="OpenDRIVE" type="206" subtype="-1" '
                   'zOffset="1.5" height="0.8" width="0.8"/></signals>\n' % (10 + rid))
        body += road(rid, 100, [geom(0, x, y, hdg, 100, "<line/>")], lanes(),
                     pred=("junction", 100), signals=sig)
    cid = 1000
    for i in arms:
        for o in arms:
            if i == o:
                continue
            xi, yi, hi = arms[i]
            xo, yo, ho = arms[o]
            # From the incoming lane's end (arm i's left lane at s=0) to the
            # outgoing lane's start (arm o's right lane at s=0).
            p0 = (xi - math.sin(hi) * W / 2, yi + math.cos(hi) * W / 2)
            h0 = hi + math.pi
            p1 = (xo + math.sin(ho) * W / 2, yo - math.cos(ho) * W / 2)
            body += connector(cid, 100, p0, h0, p1, ho, (i, "start"), (o, "start"),
                              lane_from=1, lane_to=-1)
            conns.append(f'    <connection id="{cid}" incomingRoad="{i}" connectingRoad="{cid}" '
                         f'contactPoint="start"><laneLink from="1" to="-1"/></connection>')
            cid += 1
    ctl = ""
    if signals:
        ctl = "\n".join(f'    <controller id="{200 + r}" type="0"/>' for r in sorted(signals)) + "\n"
        for r in sorted(signals):
            body += (f'  <controller id="{200 + r}" name="c{r}"><control signalId="{10 + r}" '
                     f'type="0"/></controller>\n')
    body += f'  <junction id="100" name="j">\n' + "\n".join(conns) + "\n" + ctl + "  </junction>\n"
    write(name, body)


junction_file("junction4", [0, 90, 180, 270], signals={1, 2, 3, 4}, stops=set())
junction_file("tjunction", [0, 90, 180], signals=set(), stops={2})


# A road whose right side widens from one lane to two at s = 100.
two_sections = lanes().replace('<laneSection s="0">', '<laneSection s="0">', 1)
second = lanes(right=2).split("<laneSection")[1].split("</laneSection>")[0]
two_sections = two_sections.replace("    </lanes>", '      <laneSection' + second.replace(' s="0"', ' s="100"', 1) + "</laneSection>\n    </lanes>")
write("lane_sections", road(1, 200, [geom(0, 0, 0, 0, 200, "<line/>")], two_sections))

# Two roads joined end to start without a junction: a line, then an arc.
write("two_roads",
      road(1, 100, [geom(0, 0, 0, 0, 100, "<line/>")], lanes(), succ=("road", 2, "start")) +
      road(2, 100, [geom(0, 100, 0, 0, 100, '<arc curvature="0.01"/>')], lanes(),
           pred=("road", 1, "end")))


def roundabout_file():
    """A one-way ring of four arcs (radius 30 m, counter-clockwise) with four
    two-way spokes; a junction (ids 101-104) where each spoke meets the ring."""
    R, gap, W = 30.0, 9.0, 4.0
    d = gap / R  # the angle each junction takes out of the ring, each side
    body = ""
    for k in range(4):
        th0, th1 = math.radians(90 * k) + d, math.radians(90 * (k + 1)) - d
        rid = 10 + k
        L = R * (th1 - th0)
        body += road(rid, L, [geom(0, R * math.cos(th0), R * math.sin(th0), th0 + math.pi / 2, L,
                                   f'<arc curvature="{1 / R:.9f}"/>')],
                     lanes(left=0, right=1, width=W, offset=W / 2),
                     pred=("junction", 101 + k), succ=("junction", 101 + (k + 1) % 4))
        th = math.radians(90 * k)
        body += road(20 + k, 80, [geom(0, (R + gap) * math.cos(th), (R + gap) * math.sin(th), th, 80,
                                       "<line/>")], lanes(), pred=("junction", 101 + k))
    cid = 1000
    for k in range(4):
        th = math.radians(90 * k)
        ring_in, ring_out, spoke = 10 + (k - 1) % 4, 10 + k, 20 + k
        # Ends and starts of the lanes at this junction.
        a_in = th - d
        p_ring_in = (R * math.cos(a_in), R * math.sin(a_in))
        a_out = th + d
        p_ring_out = (R * math.cos(a_out), R * math.sin(a_out))
        sp = ((R + gap) * math.cos(th), (R + gap) * math.sin(th))
        n = (-math.sin(th), math.cos(th))
        p_spoke_in = (sp[0] + n[0] * 1.75, sp[1] + n[1] * 1.75)  # lane 1 towards the ring
        p_spoke_out = (sp[0] - n[0] * 1.75, sp[1] - n[1] * 1.75)  # lane -1 away from it
        conns = []
        for (p0, h0, in_road, in_contact, in_lane), (p1, h1, out_road, out_contact) in (
                ((p_ring_in, a_in + math.pi / 2, ring_in, "end", -1), (p_ring_out, a_out + math.pi / 2, ring_out, "start")),
                ((p_ring_in, a_in + math.pi / 2, ring_in, "end", -1), (p_spoke_out, th, spoke, "start")),
                ((p_spoke_in, th + math.pi, spoke, "start", 1), (p_ring_out, a_out + math.pi / 2, ring_out, "start"))):
            body += connector(cid, 101 + k, p0, h0, p1, h1, (in_road, in_contact), (out_road, out_contact),
                              W=4.0 if in_lane == -1 else 3.5, lane_from=in_lane, lane_to=-1)
            conns.append(f'    <connection id="{cid}" incomingRoad="{in_road}" connectingRoad="{cid}" '
                         f'contactPoint="start"><laneLink from="{in_lane}" to="-1"/></connection>')
            cid += 1
        body += f'  <junction id="{101 + k}" name="ring {k}">\n' + "\n".join(conns) + "\n  </junction>\n"
    write("roundabout", body)


roundabout_file()

# Three lanes one way: -1/-2 may be changed both ways, -2/-3 not at all
# (solid), and two lanes the other way changeable only towards the centre.
write("lane_change", road(1, 150, [geom(0, 0, 0, 0, 150, "<line/>")],
                          lanes(left=2, right=3, marks={-2: "none", 1: "decrease"}).replace(
                              '<lane id="-2" type="driving" level="false"><width sOffset="0" a="3.5" b="0.0" c="0" d="0"/><roadMark sOffset="0" type="broken"',
                              '<lane id="-2" type="driving" level="false"><width sOffset="0" a="3.5" b="0.0" c="0" d="0"/><roadMark sOffset="0" type="solid"')))
