// Host stand-in for the Arduino core, only for `make sketches`: declares the subset of the API the
// sketches call, with the cores' signatures (ArduinoCore-avr, arduino-esp32), so a call that does
// not match fails to compile here. Nothing is implemented; nothing is linked.
#ifndef BODYPAD_STUB_ARDUINO_H
#define BODYPAD_STUB_ARDUINO_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define HIGH 0x1
#define LOW 0x0
#define INPUT 0x0
#define OUTPUT 0x1
#define RISING 3
#define FALLING 2

void pinMode(uint8_t pin, uint8_t mode);
void digitalWrite(uint8_t pin, uint8_t val);
int digitalRead(uint8_t pin);
void delay(unsigned long ms);
unsigned long millis(void);
unsigned long micros(void);
int analogRead(uint8_t pin);
void attachInterrupt(uint8_t interruptNum, void (*userFunc)(void), int mode);
void interrupts(void);
void noInterrupts(void);
int digitalPinToInterrupt(int pin);

class Print {
public:
    size_t write(uint8_t b);
    size_t write(const uint8_t *buffer, size_t size);
};

class HardwareSerial : public Print {
public:
    void begin(unsigned long baud);
#if defined(ARDUINO_ARCH_ESP32)
    size_t setTxBufferSize(size_t new_size);
#endif
    int availableForWrite(void);
};
extern HardwareSerial Serial;

#if defined(ARDUINO_ARCH_ESP32)
#define IRAM_ATTR
typedef enum { ADC_0db, ADC_2_5db, ADC_6db, ADC_11db } adc_attenuation_t;
void analogSetPinAttenuation(uint8_t pin, adc_attenuation_t attenuation);
uint32_t analogReadMilliVolts(uint8_t pin);
class EspClass {
public:
    uint64_t getEfuseMac();
};
extern EspClass ESP;
#else
#define INTERNAL 3
#define A0 14
void analogReference(uint8_t mode);
#endif

#endif
