# Fuse bytes of the Robostix's ATmega128, with what each bit means.
# A fuse bit is *programmed* when it reads 0.  tests/firmware/avr/test_fuses.py decodes
# these values bit by bit and checks every meaning written here.
#
# Low fuse 0x1F = 0001 1111
#   bit 7 BODLEVEL = 0  brown-out threshold 4.0 V (the board runs at 5 V)
#   bit 6 BODEN    = 0  brown-out detection on
#   bit 5 SUT1     = 0  \ with CKSEL0 = 1: crystal oscillator, BOD enabled:
#   bit 4 SUT0     = 1  /  16K CK (1 ms at 16 MHz), no added delay, after every
#                       reset (watchdog too).  The brown-out detector holds the
#                       chip in reset until the supply is up, so the 65 ms of
#                       SUT = 11 ("slowly rising power") would only black out a
#                       watchdog resume while the cart falls.
#   bit 3..0 CKSEL = 1111  external crystal/resonator, high frequency (16 MHz)
#
# High fuse 0xC7 = 1100 0111
#   bit 7 OCDEN    = 1  on-chip debug off
#   bit 6 JTAGEN   = 1  JTAG off: frees PF4-PF7 (ADC4-7) for general use
#   bit 5 SPIEN    = 0  serial (ISP) programming stays enabled - never change
#   bit 4 CKOPT    = 0  full rail-to-rail oscillator swing, needed above 8 MHz
#   bit 3 EESAVE   = 0  EEPROM kept through chip erase: tuned gains survive a reflash
#   bit 2 BOOTSZ1  = 1  \ smallest boot section (512 words); unused,
#   bit 1 BOOTSZ0  = 1  /  since BOOTRST is off
#   bit 0 BOOTRST  = 1  reset vector at 0x0000 (no boot loader)
#
# Extended fuse 0xFF = 1111 1111
#   bit 7..2       = 1  unused, read as 1
#   bit 1 M103C    = 1  ATmega103 compatibility mode OFF.  A factory-fresh
#                       ATmega128 ships with it ON: RAM layout and several
#                       peripherals then differ, and this firmware misbehaves
#                       in ways that are hard to trace.
#   bit 0 WDTON    = 1  watchdog not forced by fuse; the firmware enables it
#                       as its first action and never turns it off
LFUSE := 0x1F
HFUSE := 0xC7
EFUSE := 0xFF
