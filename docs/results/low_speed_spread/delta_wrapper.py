import sys
from cases.droplet_impact import physics
from warpsph import model
orig = physics.Fluid
d = float(sys.argv[1])
physics.Fluid = lambda *a, **kw: orig(*a, **{**kw, "delta": d})
from warpsph.app.cli import main
sys.argv = ["warpsph"] + sys.argv[2:]
sys.exit(main())
