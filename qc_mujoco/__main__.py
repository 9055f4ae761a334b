from qc_mujoco.cli import main

raise SystemExit(main())
