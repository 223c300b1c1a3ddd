"""The commands' shared door: argument grammar, exit policy, result folders; one module per
command.

What the command-line scripts share, so that every script fails the same way (the names
live in `pd_mujoco.folders`, `cli.exits` and `cli.parsing`; a command imports them there):

- `OneLineParser`: argparse whose errors are one line on stderr, exit status 2.
- `run_main(prog, main)`: a script's entry point. A `ValueError` (the package's "bad
  input" error, also raised at run time, e.g. by a run that diverges) becomes one line
  `prog: error: ...` and exit status 2; an `OSError` (disk full, ...) one line and exit
  status 1; Ctrl-C or SIGTERM one line `prog: interrupted; ...` saying what was kept, exit
  status 130 (also when the interrupt surfaces as another error first, e.g. ffmpeg, which
  the terminal's Ctrl-C reached too, closing its pipe); a reader that closed stdout
  (`| head -1`) nothing, exit status 141. No traceback in any of these. `@command(prog)`
  puts a command's `main` through it, so `pd-<name>` (the installed command, which calls
  `pd_mujoco.cli.<name>:main`), scripts/<name>.py and `main(argv)` in Python end alike.
- `claim_folder(out, force=...)`: takes a result folder at the start of a run. It refuses
  (ValueError, one line) a regular file, a symbolic link, `/`, the home folder, the
  current folder or one above it, a parent that cannot be created or written, an existing
  folder without `force`, an existing folder that is not a result folder (no `MARKER`
  file: `staged_folder` writes one into every result folder) even with `force`, and a
  folder another run is writing now (a lock `.<name>.lock` beside it, held with `flock`
  while the run lasts, so two runs started at once with the same folder cannot both
  write it). What a run killed outright left beside the folder is tidied up by the next
  claim (`_recover`). `claim_file` is the same for one output file (a video, a plot).
- `staged_folder(claim)`: writes the folder whole or not at all.
- `note_written(path)`, `warn(prog, message)`: what the interrupt line reports as kept, and
  one-line warnings; `progress_bar`: tqdm on stderr on a terminal, nothing into a file or
  with --quiet (`step_progress(bar)`: the `on_step(i, n)` hooks that move it).
- every summary is written by `pd_mujoco.studies.record.write_summary` (strict JSON).
- `add_name_values(parser, flag)` and `name_values(flag, items)`: every `NAME=VALUE` flag
  (repeatable, one or more items a use) and its one reader; on it `param_overrides`
  (`--param`: `Params.paper()` changed, within `checks.RANGES`) and
  `contact_settings` (`--contact`: overrides of the MuJoCo contact settings).

A command's shape (`pd_mujoco/cli/<name>.py`; scripts/<name>.py calls `sys.exit(main())`):

    @command("script.py")
    def main(argv=None) -> int:
        args = parser.parse_args(argv)
        out = claim_folder(args.out, force=args.force)     # before the long run
        ...                                                  # the run
        with staged_folder(out) as tmp:
            ...                                              # write into tmp
        return 0

    if __name__ == "__main__":
        sys.exit(main())

`--workers N` always means N worker processes through `pd_mujoco.executor` (optimize_gait,
atlas); threads in one process are `--threads` (bifurcation).

May import: everything (data flows params -> targets -> engines -> control -> analysis /
design / atlas -> envs / viz -> cli).
"""
