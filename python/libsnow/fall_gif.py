"""python -m libsnow.fall_gif IN.h5 OUT.gif [--preset calm|storm]: an animation of
snow falling on a scene file (libsnow.fall.fall_animation), with the numbers
that tell calm from storm."""
from ._ffi import lib
from .fall import PRESETS, fall_animation, fall_preset

_DEFAULT = lib.snow_fall_def_default()


def main(argv=None):
    import argparse

    from .scene import Scene

    parser = argparse.ArgumentParser(prog="python -m libsnow.fall_gif",
                                     description="Writes a GIF of snow falling on a scene file (SPEC 3).")
    parser.add_argument("scene", help="input scene file (.h5)")
    parser.add_argument("gif", help="output animation (.gif)")
    parser.add_argument("--preset", choices=PRESETS, help="calm (thesis Fig. 3) or storm (Fig. 4)")
    parser.add_argument("--flakes", type=int, default=4000)
    parser.add_argument("--frames", type=int, default=48)
    parser.add_argument("--steps-per-frame", type=int, default=4)
    parser.add_argument("--seed", type=int, default=_DEFAULT.seed)
    parser.add_argument("--size", type=int, nargs=2, default=(480, 360), metavar=("W", "H"))
    args = parser.parse_args(argv)
    params = fall_preset(args.preset) if args.preset else {}
    r = fall_animation(Scene.load(args.scene), args.gif, frames=args.frames, steps_per_frame=args.steps_per_frame,
                       width=args.size[0], height=args.size[1], flakes=args.flakes, seed=args.seed, **params)
    print(f"{args.gif}: {args.frames} frames; horizontal velocity variance {r.velocity_variance:.4g} m^2/s^2, "
          f"landing drift rms {r.drift_rms:.4g} m, {len(r.landing_step)} landings, {r.lost} lost")


if __name__ == "__main__":
    main()
