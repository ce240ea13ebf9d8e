from nbody_eq.cli import main

main()
