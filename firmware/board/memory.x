/* STM32F405RG / STM32F407VG: 1 MiB of flash in 12 sectors, 128 KiB of SRAM (SRAM1 112 KiB and
 * SRAM2 16 KiB, contiguous) and 64 KiB of CCM (not used: QEMU 7.2's netduinoplus2 has none, and
 * the core's blob copy needs one contiguous block).
 *
 * Flash sectors: 0-3 16 KiB, 4 64 KiB, 5-11 128 KiB. The firmware takes sectors 0-10
 * (896 KiB); sector 11 (0x080E0000, 128 KiB) holds the model blob alone, flashed separately:
 *   probe-rs download --chip STM32F405RGTx --binary-format bin --base-address 0x080E0000 models.bin
 * The ELF places nothing in MODELS (scripts/board-check.sh checks it), so flashing a new
 * firmware leaves the blob alone, and a new calibration needs no new firmware. */
MEMORY
{
  FLASH  : ORIGIN = 0x08000000, LENGTH = 896K
  MODELS : ORIGIN = 0x080E0000, LENGTH = 128K
  RAM    : ORIGIN = 0x20000000, LENGTH = 128K
}

/* The blob's region, read by src/blob.rs. */
_models_start = ORIGIN(MODELS);
_models_length = LENGTH(MODELS);
/* The start of RAM as memory.x says it (flip-link moves ORIGIN(RAM) up to put the stack below
 * the statics): the bottom of the stack the painting in src/stack.rs covers. */
_board_ram_start = 0x20000000;
