"""DVC stages: simulate -> aggregate -> plot -> report (and record). Each is a thin ``main()``."""
