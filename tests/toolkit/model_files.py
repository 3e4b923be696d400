"""Small model files built with the same machinery as the paper's (test helpers)."""


def sdof(m=100.0, k=4.0e4, c=200.0, source_amp=0.0, source_f=0.0):
    """A mass on a spring-damper to the left road track, optionally with a sine force on it."""
    text = f"""
[model]
name = "sdof"
[[bodies]]
name = "mass"
mass_kg = {m}
heave = "x"
[[connections]]
name = "spring"
a = {{ ground = "left_track" }}
b = {{ body = "mass" }}
stiffness = {k}
damping = {c}
"""
    if source_amp:
        text += f"""
[[sources]]
name = "F"
body = "mass"
terms = [{{ amplitude = {source_amp}, frequency_hz = {source_f} }}]
"""
    return text


def quarter_car(ms=400.0, mu=40.0, ks=2.0e4, cs=1500.0, kt=2.0e5):
    """Sprung mass on a suspension to the unsprung mass on a tyre to the left road track."""
    return f"""
[model]
name = "quarter-car"
[parameters]
ks = {{ value = {ks}, unit = "N/m", range = [1.0e4, 4.0e4] }}
[[bodies]]
name = "sprung"
mass_kg = {ms}
heave = "xs"
[[bodies]]
name = "unsprung"
mass_kg = {mu}
heave = "xu"
[[connections]]
name = "suspension"
a = {{ body = "unsprung" }}
b = {{ body = "sprung" }}
stiffness = "ks"
damping = {cs}
[[connections]]
name = "tyre"
a = {{ ground = "left_track" }}
b = {{ body = "unsprung" }}
stiffness = {kt}
damping = 0.0
"""
