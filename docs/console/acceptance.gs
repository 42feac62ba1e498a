# The console's acceptance session (issue 8), run by docs/console/make.sh on biaxial_small:
# run to its first precursor, snap the sliding and ke views before, at and after it, rewind
# to before it, run it again with half the time step and ten times denser output, and record
# a short movie of the second run (its precursors and stills at its first).
set render.size 640x360
until phase >= 2                 # the end of the preparation (t = 50)
until f_over_f0 >= 1.75          # shortly before the first precursor (f/f0 ~ 1.80)
mark before
save runs/console-before.h5 --force     # this moment as a run file (for `grainscope step` or resume)
get max(sliding)
view sliding
snap docs/console/before-sliding.png
view ke
snap docs/console/before-ke.png
until precursor                  # stops at the row where the detector confirms it
events
get sliding / max(sliding)
view sliding
snap docs/console/at-sliding.png
view ke
snap docs/console/at-ke.png
run 0.5
view sliding
snap docs/console/after-sliding.png
view ke
snap docs/console/after-ke.png
show
rewind before                    # bit-identical: the same state as at `mark before`
set integrator.steps_per_contact 100    # dt halved
set output.sample_interval 0.001
set output.dense_interval 0.0001
record runs/console-rerun-movie.mp4 every t=0.05
until precursor                  # the first precursor of the second run
events
get sliding / max(sliding)
view sliding
snap docs/console/rerun-at-sliding.png
view ke
snap docs/console/rerun-at-ke.png
until f_over_f0 >= 1.8142        # as far as the first run's "after"
record stop
events
save runs/console-rerun.h5 --force
quit
