"""Pictures and video: the MuJoCo renderer, the OpenGL backend choice, mp4 writing.

May import: the base modules, targets, engines, control, analysis (data flows params ->
targets -> engines -> control -> analysis / design / atlas -> envs / viz -> cli).
"""
