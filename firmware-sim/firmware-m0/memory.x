/* Memory map for the Cortex-M0 example, read by cortex-m-rt's link.x.
 *
 * QEMU's micro:bit (nRF51822-QFAA): 256 KiB of flash at 0x0000_0000, 16 KiB of RAM at
 * 0x2000_0000. An RP2040 puts its flash at 0x1000_0000 behind a 256-byte second-stage
 * boot loader (the rp2040-boot2 crate, in a `.boot2` section before the vector table) and
 * has 264 KiB of RAM at 0x2000_0000: set these two lines and add that section for it.
 */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 16K
}
