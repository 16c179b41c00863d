"""Run the warpsph CLI with the droplet case's Numerics fields overridden: numerics_run.py KEY=VALUE,... ARGS..."""
import sys
from cases.droplet_impact import physics
orig = physics.Numerics
kw = {}
for item in sys.argv[1].split(","):
    k, v = item.split("=")
    kw[k] = (v.lower() == "true") if v.lower() in ("true", "false") else (float(v) if v[0].isdigit() else v)
physics.Numerics = lambda *a, **k: orig(*a, **{**k, **kw})
from warpsph.app.cli import main
sys.argv = ["warpsph"] + sys.argv[2:]
sys.exit(main())
