# End-to-end scenario tests: filled in by the harness work.
