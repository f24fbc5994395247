/* freefloat bare-metal image for the Cortex-M7 (qemu-system-arm -M mps2-an500; the memory map of
 * a SAMV71-class part: code from 0x0, SRAM at 0x20000000).
 *
 * The regions ARE the budgets of issue 5 for N = 3: 256 KiB of flash for code, read-only data and
 * the initial values of .data; 64 KiB of static RAM for .data + .bss (+ TLS); the stack has its
 * own 16 KiB region above it. An image that does not fit fails to link. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   (rw)  : ORIGIN = 0x20000000, LENGTH = 64K
  STACK (rw)  : ORIGIN = 0x20010000, LENGTH = 16K
}

PHDRS
{
  text PT_LOAD;
  ram PT_LOAD;
  ram_init PT_LOAD;
  tls PT_TLS;
}

SECTIONS
{
  .vectors : {
    KEEP(*(.vectors))
  } >FLASH :text

  .text : {
    *(.text.unlikely .text.unlikely.*)
    *(.text.startup .text.startup.*)
    *(.text .text.*)
    *(.rodata .rodata.*)
    *(.data.rel.ro .data.rel.ro.*)
    . = ALIGN(8);
    PROVIDE_HIDDEN(__preinit_array_start = .);
    KEEP(*(.preinit_array))
    PROVIDE_HIDDEN(__preinit_array_end = .);
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT_BY_INIT_PRIORITY(.init_array.*) SORT_BY_INIT_PRIORITY(.ctors.*)))
    KEEP(*(.init_array .ctors))
    PROVIDE_HIDDEN(__init_array_end = .);
    /* Never run (the image ends with a semihosting exit), but kept for the tools. */
    KEEP(*(.fini_array .dtors))
  } >FLASH :text

  /* -fno-exceptions everywhere: only "can't unwind" entries, no unwinder is linked. */
  .ARM.exidx : {
    PROVIDE(__exidx_start = .);
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    PROVIDE(__exidx_end = .);
  } >FLASH :text

  .data : ALIGN(8) {
    *(.data .data.*)
    . = ALIGN(8);
  } >RAM AT>FLASH :ram_init
  __data_start = ADDR(.data);
  __data_source = LOADADDR(.data);

  /* picolibc keeps errno in thread-local storage: one TLS block, initialised like .data. */
  .tdata : ALIGN(8) {
    *(.tdata .tdata.* .gnu.linkonce.td.*)
    __data_end = .;
  } >RAM AT>FLASH :tls :ram_init
  __tls_base = ADDR(.tdata);
  __data_source_end = LOADADDR(.tdata) + SIZEOF(.tdata);

  .tbss (NOLOAD) : {
    *(.tbss .tbss.* .gnu.linkonce.tb.*)
    *(.tcommon)
    __tls_end = .;
  } >RAM AT>RAM :tls :ram
  __bss_start = ADDR(.tbss);
  __tls_align = MAX(ALIGNOF(.tdata), ALIGNOF(.tbss));
  __arm32_tls_tcb_offset = MAX(8, __tls_align);

  /* The linker does not advance '.' over .tbss: make room for it. */
  .tbss_space (NOLOAD) : {
    . = ADDR(.tbss);
    . = . + SIZEOF(.tbss);
  } >RAM AT>RAM :ram

  .bss (NOLOAD) : {
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } >RAM AT>RAM :ram

  /* No heap: nothing may call malloc (tools/targets/check_heap.py proves it from the symbols). */
  .stack (NOLOAD) : {
    . = ALIGN(8);
    __stack_limit = .;
    . = ORIGIN(STACK) + LENGTH(STACK);
    __stack_top = .;
  } >STACK

  /DISCARD/ : {
    *(.ARM.extab* .gnu.linkonce.armextab.*)
    *(.eh_frame .eh_frame.* .gcc_except_table .gcc_except_table.*)
  }
}
