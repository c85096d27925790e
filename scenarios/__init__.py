"""The paper's scenario files, packaged as `platoon.paper_scenarios` (data only)."""
