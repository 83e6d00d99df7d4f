from limmt.cli import main

main()
